"""The `simulate` workload of benches/simulate.rs written as a user's SciPy script would:
eq. (11) of the paper vectorised with NumPy, integrated over 50 periods by
solve_ivp(RK45, rtol=1e-10) with the same absolute tolerance as peristalsis
(rtol * L * N * max|eps| = 1.5e-9). Prints the best wall time of 3 runs and the displacement."""
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

N, L, P, A, DPHI, T, K = 50, 1.0, 100.0, 0.3, 2 * np.pi / 10, 1.0, 50
RTOL = 1e-10
ATOL = RTOL * L * N * A
phase = np.arange(1, N + 1) * DPHI
omega = 2 * np.pi / T


def rhs(t, x):
    eps = A * np.sin(omega * t + phase)
    rate = A * omega * np.cos(omega * t + phase)
    logw = (1.0 - P) * np.log1p(eps)
    w = np.exp(logw - logw.max())
    prefix = np.concatenate(([0.0], np.cumsum(rate)[:-1]))
    return [-0.5 * L * np.dot(w, rate + 2.0 * prefix) / w.sum()]


def main():
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        sol = solve_ivp(rhs, (0.0, K * T), [0.0], method="RK45", rtol=RTOL, atol=ATOL)
        best = min(best, time.perf_counter() - t0)
    print(f"scipy_seconds {best:.6f}")
    print(f"scipy_displacement {sol.y[0, -1]:.15e}")
    print(f"scipy_steps {sol.t.size - 1}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
