"""Baseline for benches/body_gait.rs: the optimal gait of a heterogeneous body as a user's SciPy
script would compute it once V_A and G_A are known, scipy.linalg.eigh(1j*V_A, G_A) with
eigenvectors, keeping the largest eigenpair. The matrices are the ones the Rust bench solves,
written by it (BODY_GAIT_MATRICES=DIR cargo bench ... --bench body_gait): N, M, the Rust
eigenvalue, V_A and G_A as little-endian f64. Best of 3 per N; checks SciPy's eigenvalue
against the Rust one (relative difference printed, failure above 1e-9: both are backward-stable
solves of a pencil whose top eigenvalue is well separated).
Usage: python3 benches/scipy_body_gait.py DIR"""
import sys
import time

import numpy as np
import scipy.linalg


def load(path):
    a = np.fromfile(path, dtype="<f8")
    n, m, lam = int(a[0]), int(a[1]), a[2]
    v = a[3 : 3 + m * m].reshape(m, m)
    g = a[3 + m * m : 3 + 2 * m * m].reshape(m, m)
    return n, m, lam, v, g


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    ok = True
    for n in (100, 1000):
        n_, m, lam_rust, v, g = load(f"{sys.argv[1]}/body_gait_n{n}.f64")
        assert n_ == n and np.allclose(v, -v.T, atol=0) and np.allclose(g, g.T, atol=0)
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            vals, vecs = scipy.linalg.eigh(1j * v, g)
            lam, e = vals[-1], vecs[:, -1]
            best = min(best, time.perf_counter() - t0)
        rel = abs(lam - lam_rust) / lam_rust
        ok = ok and rel <= 1e-9
        print(f"scipy_body_gait_n{n} {best:.6f} M {m} lambda {lam:.15e} rust {lam_rust:.15e} rel_diff {rel:.2e}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
