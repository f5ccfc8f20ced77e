#!/usr/bin/python3
"""Golden files for tests/eval/test_beats.cpp: the first canonical correlation (GENEA 2022's CCA
measure) by Bjorck and Golub's method - QR of the centred matrices, then the top singular value
of Qx^T Qy - an algorithm independent of ours (whitened cross-covariance). Writes into
tests/fixtures/beats/: cca_x.npy [300, 6], cca_y.npy [300, 5] (y mixes x nonlinearly with noise)
and cca_r.npy [1].
Run: /usr/bin/python3 tests/reference/make_cca_golden.py
"""
import os

import numpy as np
from scipy import linalg

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "beats")


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(2022)
    x = rng.standard_normal((300, 6)).cumsum(0) * 0.2
    y = np.tanh(x[:, :5] @ rng.standard_normal((5, 5))) + 0.5 * rng.standard_normal((300, 5))
    qx, _ = linalg.qr(x - x.mean(0), mode="economic")
    qy, _ = linalg.qr(y - y.mean(0), mode="economic")
    r = linalg.svdvals(qx.T @ qy)[0]
    np.save(os.path.join(OUT, "cca_x.npy"), x)
    np.save(os.path.join(OUT, "cca_y.npy"), y)
    np.save(os.path.join(OUT, "cca_r.npy"), np.array([r]))
    print("first canonical correlation", r)


if __name__ == "__main__":
    main()
