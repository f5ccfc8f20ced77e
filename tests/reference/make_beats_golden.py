#!/usr/bin/python3
"""Golden files for tests/eval/test_beats.cpp: beat consistency as BEAT defines it (PantoMatrix's
metric: central-difference joint speed, motion beats = scipy.signal.argrelextrema(np.less, order 7)
where the speed exceeds 0.1 x the joint's mean speed, sigma 0.3 s), on synthetic positions with
known speed minima. Writes into tests/fixtures/beats/:
  positions.npy [300, 12]   4 joints at 30 fps: three move on ellipses (speed minima where the
                            motion is along the short axis), one stands still
  audio_times.npy [k]       audio beat times (seconds)
  minima_j<J>.npy           frames of the motion beats of joint J
  score.npy [1]             the beat consistency (each joint's own mean speed as reference)
Run: /usr/bin/python3 tests/reference/make_beats_golden.py
"""
import os

import numpy as np
from scipy.signal import argrelextrema

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "beats")
FPS, SIGMA, ORDER, THRESHOLD = 30.0, 0.3, 7, 0.1


def main():
    os.makedirs(OUT, exist_ok=True)
    t = np.arange(300) / FPS
    pos = np.zeros((300, 12))
    for j, (w, phase, a, b) in enumerate([(2.0, 0.0, 10, 2), (3.1, 0.7, 6, 1.5), (1.3, 2.0, 12, 4)]):
        pos[:, 3 * j] = a * np.sin(w * t + phase)
        pos[:, 3 * j + 1] = 100 + b * np.cos(w * t + phase)
        pos[:, 3 * j + 2] = 5.0 * j
    pos[:, 9:12] = [1, 2, 3]  # at rest: no beats
    audio = np.array([0.5, 1.3, 2.0, 3.7, 5.2, 6.0, 8.8])
    scores = []
    for j in range(4):
        speed = np.linalg.norm(np.gradient(pos[:, 3 * j:3 * j + 3], axis=0), axis=1) * FPS
        minima = argrelextrema(speed, np.less, order=ORDER)[0]
        minima = minima[speed[minima] > THRESHOLD * speed.mean()]
        np.save(os.path.join(OUT, f"minima_j{j}.npy"), minima.astype(np.int64))
        times = minima / FPS
        if len(times) == 0:
            scores.append(0.0)
            continue
        d = np.abs(audio[:, None] - times[None, :]).min(axis=1)
        scores.append(np.mean(np.exp(-d ** 2 / (2 * SIGMA ** 2))))
    np.save(os.path.join(OUT, "positions.npy"), pos)
    np.save(os.path.join(OUT, "audio_times.npy"), audio)
    np.save(os.path.join(OUT, "score.npy"), np.array([np.mean(scores)]))
    print("per joint", scores, "score", np.mean(scores))


if __name__ == "__main__":
    main()
