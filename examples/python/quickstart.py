#!/usr/bin/env python3
"""Quickstart: speech in, gestures out, a plot of what came out.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/quickstart.py \
        [--model demo-out/run/model.safetensors] [--audio speech.wav] [--out quickstart.png]

Loads a model (by default the one `transgesture demo --out demo-out` trains), generates BVH
motion from a WAV file, writes it next to the PNG, and plots a few joint angles and the
height of the right wrist (forward kinematics) over time.
"""
import argparse
import os
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import transgesture as tg  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="demo-out/run/model.safetensors")
    ap.add_argument("--audio", default=str(ROOT / "tests/fixtures/mfcc/speech_16k.wav"))
    ap.add_argument("--out", default="quickstart.png")
    args = ap.parse_args()

    gen = tg.Generator.load(args.model)
    info = gen.info
    print(f"model: {len(info['joints'])} joints, {info['fps']:g} fps, "
          f"latency {1000 * info['latency_seconds']:.1f} ms")

    out = gen.generate(args.audio)  # a WAV path; a float32 array + rate works too
    bvh_path = os.path.splitext(args.out)[0] + ".bvh"
    out.to_bvh(bvh_path)
    print(f"{out.num_frames} frames ({out.num_frames / out.fps:.1f} s) -> {bvh_path}")

    t = np.arange(out.num_frames) / out.fps
    channels = info["channels"]
    wanted = ["b_head.Xrotation", "b_r_forearm.Yrotation", "b_l_forearm.Yrotation", "b_r_arm.Zrotation"]
    shown = [c for c in wanted if c in channels] or channels[6:10]

    motion = out.bvh
    pos = tg.positions(motion)  # [frames, 3 * joints], file units (cm)
    wrist = motion.joint_names.index("b_r_wrist") if "b_r_wrist" in motion.joint_names else len(motion.joint_names) - 1
    height = pos[:, 3 * wrist + 1]  # Y is up in the GENEA skeleton

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for c in shown:
        ax1.plot(t, out.frames[:, channels.index(c)], label=c)
    ax1.set_ylabel("angle (degrees)")
    ax1.legend(loc="upper right", fontsize=8)
    ax1.set_title(f"Gestures generated from {os.path.basename(args.audio)}")
    ax2.plot(t, height, color="tab:red")
    ax2.set_ylabel(f"{motion.joint_names[wrist]} height (cm)")
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"plot -> {args.out}")


if __name__ == "__main__":
    main()
