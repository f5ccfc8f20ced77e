#!/usr/bin/python3
"""Golden files for tests/test_savgol.cpp: scipy.signal.savgol_filter(x, w, p, axis=0,
mode='interp') on a fixed random signal. Run with /usr/bin/python3 (scipy 1.10):
    /usr/bin/python3 tests/reference/make_savgol_golden.py
Writes tests/fixtures/savgol/input.npy ([40, 3] float64) and out_w<W>_p<P>.npy per case, plus
input13.npy / out13_w13_p3.npy (input exactly one window long)."""
import os
import numpy as np
from scipy.signal import savgol_filter

out_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "savgol")
os.makedirs(out_dir, exist_ok=True)
rng = np.random.default_rng(2022)
t = np.arange(40)[:, None]
x = np.sin(t * np.array([0.1, 0.3, 0.7])) + 0.2 * rng.standard_normal((40, 3))
np.save(os.path.join(out_dir, "input.npy"), x)
for w, p in [(13, 3), (5, 2), (7, 0), (9, 4), (31, 5), (3, 1)]:
    np.save(os.path.join(out_dir, f"out_w{w}_p{p}.npy"), savgol_filter(x, w, p, axis=0, mode="interp"))
x13 = x[:13]
np.save(os.path.join(out_dir, "input13.npy"), x13)
np.save(os.path.join(out_dir, "out13_w13_p3.npy"), savgol_filter(x13, 13, 3, axis=0, mode="interp"))
