#!/usr/bin/python3
"""Golden files for tests/eval/test_frechet.cpp: the Frechet distance of two sample sets as the
GENEA numerical evaluations compute it (np.cov with N-1, scipy.linalg.sqrtm of the covariance
product, real part, ||mu1-mu2||^2 + tr(S1) + tr(S2) - 2 tr(sqrtm(S1 S2))).
Run: /usr/bin/python3 tests/reference/make_frechet_golden.py
Writes tests/fixtures/frechet/<case>_a.npy, <case>_b.npy (rows are samples, float64) and
<case>_fd.npy ([1] float64) for the cases random, correlated and nearly_singular.
"""
import os

import numpy as np
from scipy import linalg

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "frechet")


def frechet(a, b):
    mu1, mu2 = a.mean(0), b.mean(0)
    s1, s2 = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    covmean, _ = linalg.sqrtm(s1.dot(s2), disp=False)
    covmean = covmean.real
    d = mu1 - mu2
    return d.dot(d) + np.trace(s1) + np.trace(s2) - 2 * np.trace(covmean)


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(14)
    cases = {}
    cases["random"] = (rng.standard_normal((200, 8)), 0.5 + 1.5 * rng.standard_normal((150, 8)))
    mix = rng.standard_normal((16, 16))
    cases["correlated"] = (rng.standard_normal((300, 16)) @ mix,
                           rng.standard_normal((250, 16)) @ (mix + 0.3 * rng.standard_normal((16, 16))) + 1.0)
    # Rank 3 in 10 dimensions plus noise of 1e-4: covariances with 7 eigenvalues near 1e-8.
    base_a, base_b = rng.standard_normal((3, 10)), rng.standard_normal((3, 10))
    cases["nearly_singular"] = (rng.standard_normal((120, 3)) @ base_a + 1e-4 * rng.standard_normal((120, 10)),
                                rng.standard_normal((100, 3)) @ base_b + 1e-4 * rng.standard_normal((100, 10)))
    for name, (a, b) in cases.items():
        np.save(os.path.join(OUT, name + "_a.npy"), a)
        np.save(os.path.join(OUT, name + "_b.npy"), b)
        np.save(os.path.join(OUT, name + "_fd.npy"), np.array([frechet(a, b)]))
        print(name, frechet(a, b))


if __name__ == "__main__":
    main()
