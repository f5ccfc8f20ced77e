#!/usr/bin/python3
"""Writes the MFCC golden files in tests/fixtures/mfcc/ with torchaudio 0.13 (Debian's
python3-torchaudio). Run with /usr/bin/python3 from the repo root:

    /usr/bin/python3 tests/reference/make_mfcc_golden.py

Inputs are 16-bit mono 16 kHz WAVs, so torchaudio and our C++ reader see exactly the same
samples (int16 / 32768). The speech clip was made once with
    espeak-ng -w speech22k.wav "The quick brown fox jumps over the lazy dog."
    sox speech22k.wav -r 16000 -b 16 -c 1 tests/fixtures/mfcc/speech_16k.wav
and is committed; it is only regenerated when missing. The other inputs are synthesised here
with a fixed seed.

For each input NAME this writes
  NAME_mfcc.npy    torchaudio.transforms.MFCC(..., hop_length=533), whole-clip floor, [frames, 13]
  NAME_logmel.npy  the same mel spectrogram in dB before the floor, [frames, 26]
  NAME_floor.npy   the whole-clip floor torchaudio applied (max dB - 80), shape (1,)
"""
import os
import subprocess
import sys

import numpy as np
import scipy.io.wavfile
import torch
import torchaudio

HOP = 533
SR = 16000
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "mfcc")


def make_speech(path):
    tmp = path + ".22k.wav"
    subprocess.check_call(["espeak-ng", "-w", tmp, "The quick brown fox jumps over the lazy dog."])
    subprocess.check_call(["sox", tmp, "-r", str(SR), "-b", "16", "-c", "1", path])
    os.remove(tmp)


def synth_inputs():
    rng = np.random.default_rng(20221107)
    t = np.arange(SR) / SR
    return {
        # 30 hops exactly: the last frame is centred one past the last sample (1 + N // hop).
        "noise": rng.uniform(-0.5, 0.5, HOP * 30),
        "tone": 0.4 * np.sin(2 * np.pi * 440 * t) + 0.2 * np.sin(2 * np.pi * 1000 * t),
        "silence": np.zeros(SR // 2),  # digital zero: every mel power clamps to amin
        "quiet": rng.integers(-2, 3, SR // 2) / 32768.0,  # +-2 LSB
    }


def write_wav16(path, x):
    pcm = np.clip(np.round(np.asarray(x) * 32768.0), -32768, 32767).astype(np.int16)
    scipy.io.wavfile.write(path, SR, pcm)


def read_wav16(path):
    rate, pcm = scipy.io.wavfile.read(path)
    assert rate == SR and pcm.dtype == np.int16 and pcm.ndim == 1, path
    return torch.from_numpy(pcm.astype(np.float32) / 32768.0)


def golden(name, wav):
    x = read_wav16(wav).unsqueeze(0)
    melkwargs = {"n_fft": 400, "win_length": 400, "hop_length": HOP, "n_mels": 26}
    mfcc = torchaudio.transforms.MFCC(sample_rate=SR, n_mfcc=13, melkwargs=melkwargs)
    out = mfcc(x)[0].T.contiguous()  # [frames, 13]
    mel = mfcc.MelSpectrogram(x)
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)(mel)[0].T.contiguous()
    floor = float(db.max()) - 80.0
    # Self-check: floor + DCT of our un-floored dB must reproduce torchaudio's MFCC.
    redo = torch.matmul(torch.clamp(db, min=floor), mfcc.dct_mat)
    assert torch.allclose(redo, out, atol=1e-4), name
    assert out.shape[0] == 1 + x.shape[1] // HOP
    np.save(os.path.join(OUT, name + "_mfcc.npy"), out.numpy().astype(np.float32))
    np.save(os.path.join(OUT, name + "_logmel.npy"), db.numpy().astype(np.float32))
    np.save(os.path.join(OUT, name + "_floor.npy"), np.array([floor], dtype=np.float64))
    print(f"{name}: {x.shape[1]} samples -> {out.shape[0]} frames, floor {floor:.3f} dB")


def main():
    os.makedirs(OUT, exist_ok=True)
    speech = os.path.join(OUT, "speech_16k.wav")
    if not os.path.exists(speech):
        make_speech(speech)
    golden("speech", speech)
    for name, x in synth_inputs().items():
        wav = os.path.join(OUT, name + "_16k.wav")
        write_wav16(wav, x)
        golden(name, wav)
    print("torch", torch.__version__, "torchaudio", torchaudio.__version__, file=sys.stderr)


if __name__ == "__main__":
    main()
