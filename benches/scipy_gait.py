"""Baseline for benches/gait.rs, as a user's SciPy script would compute the optimal gait:
V and G from the paper's closed forms, then scipy.linalg.eigh(1j*V, G) with eigenvectors,
keeping the largest eigenpair. Single gaits at N = 50, 250, 1000 (best of 3) and the sweep
N = 3..250 x 20 values of w (one pass). Prints seconds per case."""
import sys
import time

import numpy as np
import scipy.linalg


def v_matrix(n, l, p):
    i = np.arange(1, n + 1)[:, None]
    j = np.arange(1, n + 1)[None, :]
    upper = l * (p - 1) * (i - j + n) / (2 * n * n)
    return np.where(i < j, upper, 0.0) - np.where(i < j, upper, 0.0).T


def g_matrix(n, l, w):
    i = np.arange(1, n + 1)[:, None].astype(float)
    j = np.arange(1, n + 1)[None, :].astype(float)
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    g = l**3 / (4 * n) * (2 * lo - 1) * (2 * (n - hi) + 1)
    d = np.arange(1, n + 1, dtype=float)
    g[np.diag_indices(n)] = l**3 / (12 * n) * (4 * n * (3 * d - 2) - 3 * (2 * d - 1) ** 2) + w
    return g


def gait(n, p=100.0, w=1.0, l=1.0):
    vals, vecs = scipy.linalg.eigh(1j * v_matrix(n, l, p), g_matrix(n, l, w))
    return vals[-1], vecs[:, -1]


def main():
    for n in (50, 250, 1000):
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            lam, _ = gait(n)
            best = min(best, time.perf_counter() - t0)
        print(f"scipy_gait_n{n} {best:.6f} lambda {lam:.15e}")
    ws = [0.0] + list(np.logspace(-2, 2, 19))
    t0 = time.perf_counter()
    acc = 0.0
    for n in range(3, 251):
        for w in ws:
            lam, _ = gait(n, 100.0, w)
            acc += lam
    print(f"scipy_sweep {time.perf_counter() - t0:.6f} sum_lambda {acc:.15e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
