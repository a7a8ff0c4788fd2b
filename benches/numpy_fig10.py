"""Baseline for benches/fig10.rs: the Figure 10 wavenumber map (optimal wavenumber k* of the
periodic crawler) on N = 3..250 x 200 values of w (0, then 10**(-3 + 5i/198), i = 0..198),
L = 1, p = 100, computed three ways, each timed over the whole grid with time.perf_counter in
this one Python process (NumPy's BLAS may use threads; the count is printed):

  dense    what a user's script does: at every grid point the dense V and G (closed forms of
           section 3.2), the dense J_per of eq. (41), V_u* = J_per^T V J_per and
           G_u* = J_per^T G J_per, their first rows, and the FFT of both;
  rows     point by point, only the first rows of V_u* and G_u*, from rows 0 and 1 of V and G
           (O(N), vectorized over the row), then the FFT;
  batched  the rows method with all 200 values of w of one N in one (200, N) array and one
           batched FFT per N (248 NumPy passes instead of 49 600).

Mode eigenvalues mu_k = Re(i vhat_k) / Re(ghat_k), vhat_k = sum_j c_j exp(+2 pi i j k / N)
(= N * ifft(c)); k* is the k in 1..N//2 with the largest |mu_k|, scanned in increasing k, a
later k replacing the current one only if larger by more than a relative 1e-14 (the rule of
peristalsis' periodic_optimum). The three maps must agree; the dense one is written as CSV
N,w,k to --out.

  python3 benches/numpy_fig10.py [--out /tmp/numpy_fig10.csv]
  python3 benches/numpy_fig10.py --compare RUST.csv [--out /tmp/numpy_fig10.csv]

The second form times nothing: it compares a map written by the Rust bench
(FIG10_MAP=RUST.csv cargo bench -p peristalsis-suite --bench fig10) with the NumPy map at
--out, and explains every differing point by the gap between the two modes' |mu|."""
import argparse
import ctypes
import glob
import os
import sys
import time

import numpy as np

L, P = 1.0, 100.0
NS = list(range(3, 251))
WS = [0.0] + [10.0 ** (-3 + 5 * i / 198) for i in range(199)]
TIE = 1.0 + 1e-14


# ---- closed forms (0-based indices; entry-wise for the rows, whole matrices for dense) --------
# V_ij = L (p-1) (N + i - j) / (2 N^2) for i < j, skew-symmetric (the shift to 0-based indices
# leaves i - j unchanged).
def v_entries(i, j, n):
    s = L * (P - 1.0) / (2.0 * n * n)
    return np.where(i < j, s * (n + i - j), np.where(i > j, -s * (n + j - i), 0.0))


# G_ij = L^3/(4N) (2a-1)(2(N-b)+1), a = min(i,j), b = max(i,j) (1-based), off the diagonal;
# G_ii = L^3/(12N) [4N(3i-2) - 3(2i-1)^2] + w.
def g_entries(i, j, n, w):
    a = np.minimum(i, j) + 1.0
    b = np.maximum(i, j) + 1.0
    off = L**3 / (4.0 * n) * (2.0 * a - 1.0) * (2.0 * (n - b) + 1.0)
    diag = L**3 / (12.0 * n) * (4.0 * n * (3.0 * a - 2.0) - 3.0 * (2.0 * a - 1.0) ** 2) + w
    return np.where(i == j, diag, off)


def j_per(n):
    j = np.eye(n) / L - np.eye(n, k=-1) / L
    j[0, n - 1] = -1.0 / L
    return j


# ---- choice of k* ---------------------------------------------------------------------------
def pick(a):
    """k* (1-based) for a = |mu_1..mu_{N//2}|, exactly as the sequential scan
    `if a_k > best * (1 + 1e-14): best, arg = a_k, k` starting from best = -inf.
    The scan's state after the last k whose a_k beats (1 + 1e-14) x (max of the earlier ones) is
    (a_k, k) whatever came before; after it only values above a_k can move it."""
    prev = np.concatenate(([-np.inf], np.maximum.accumulate(a)[:-1]))
    k0 = np.flatnonzero(a > prev * TIE)[-1]
    best, arg = a[k0], k0
    for k in np.flatnonzero(a[k0 + 1 :] > best) + k0 + 1:
        if a[k] > best * TIE:
            best, arg = a[k], k
    return arg + 1, best


def pick_rows(a):
    """pick() for every row of a 2-D array."""
    prev = np.concatenate(
        (np.full((a.shape[0], 1), -np.inf), np.maximum.accumulate(a, axis=1)[:, :-1]), axis=1
    )
    beats = a > prev * TIE
    k0 = a.shape[1] - 1 - np.argmax(beats[:, ::-1], axis=1)
    rows = np.arange(a.shape[0])
    best = a[rows, k0]
    later = (a > best[:, None]) & (np.arange(a.shape[1])[None, :] > k0[:, None])
    k = k0.copy()
    for r in np.flatnonzero(later.any(axis=1)):  # near-ties only: rare
        k[r] = pick(a[r])[0] - 1
        best[r] = a[r, k[r]]
    return k + 1, best


def mu_from_rows(cv, cg):
    """mu_k for k = 0..N-1 (last axis; mu_0 = 0: the constant mode is the kernel of J_per) from
    the first rows of V_u* and G_u* (cv may be one row for a stack cg)."""
    n = cv.shape[-1]
    vhat = n * np.fft.ifft(cv, axis=-1)
    ghat = n * np.fft.ifft(cg, axis=-1)
    mu = np.zeros(np.broadcast_shapes(vhat.shape, ghat.shape))
    mu[..., 1:] = (1j * vhat[..., 1:]).real / ghat[..., 1:].real
    return mu


# ---- the three methods ----------------------------------------------------------------------
def v_dense(n):
    k = np.arange(n, dtype=float)
    d = k[:, None] - k[None, :]  # i - j
    upper = np.where(d < 0, L * (P - 1.0) / (2.0 * n * n) * (n + d), 0.0)
    return upper - upper.T


def g_dense(n, w):
    k = np.arange(1, n + 1, dtype=float)
    a, b = np.minimum.outer(k, k), np.maximum.outer(k, k)
    g = L**3 / (4.0 * n) * (2.0 * a - 1.0) * (2.0 * (n - b) + 1.0)
    g[np.diag_indices(n)] = L**3 / (12.0 * n) * (4.0 * n * (3.0 * k - 2.0) - 3.0 * (2.0 * k - 1.0) ** 2) + w
    return g


def point_dense(n, w):
    jp = j_per(n)
    vu = jp.T @ v_dense(n) @ jp
    gu = jp.T @ g_dense(n, w) @ jp
    mu = mu_from_rows(vu[0], gu[0])
    return pick(np.abs(mu[1 : n // 2 + 1]))


def first_row(m01):
    """First row of J_per^T M J_per from rows 0 and 1 of M (last axis = column index):
    J_per e_0 = (e_0 - e_1)/L gives d = (M_0 - M_1)/L, and (d J_per)_j = (d_j - d_{j+1 mod N})/L."""
    d = (m01[..., 0, :] - m01[..., 1, :]) / L
    return (d - np.roll(d, -1, axis=-1)) / L


def rows(n, w):
    """First rows of V_u* and G_u* in O(N), from rows 0 and 1 of the closed forms."""
    i = np.arange(2)[:, None]
    j = np.arange(n)[None, :]
    return first_row(v_entries(i, j, n)), first_row(g_entries(i, j, n, w))


def point_rows(n, w):
    mu = mu_from_rows(*rows(n, w))
    return pick(np.abs(mu[1 : n // 2 + 1]))


def n_batched(n, ws):
    i = np.arange(2)[:, None]
    j = np.arange(n)[None, :]
    cv = first_row(v_entries(i, j, n))
    cg = first_row(g_entries(i[None], j[None], n, ws[:, None, None]))
    mu = mu_from_rows(cv, cg)
    return pick_rows(np.abs(mu[:, 1 : n // 2 + 1]))


def run_pointwise(point):
    ks = np.empty(len(NS) * len(WS), dtype=np.int64)
    mus = np.empty(len(ks))
    t0 = time.perf_counter()
    idx = 0
    for n in NS:
        for w in WS:
            ks[idx], mus[idx] = point(n, w)
            idx += 1
    return time.perf_counter() - t0, ks, mus


def run_batched():
    ws = np.array(WS)
    ks = np.empty((len(NS), len(WS)), dtype=np.int64)
    mus = np.empty(ks.shape)
    t0 = time.perf_counter()
    for r, n in enumerate(NS):
        ks[r], mus[r] = n_batched(n, ws)
    return time.perf_counter() - t0, ks.ravel(), mus.ravel()


# ---- bookkeeping ----------------------------------------------------------------------------
def blas_threads():
    """OpenBLAS thread count of this NumPy (the bundled scipy-openblas), or None."""
    libs = os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs")
    for path in glob.glob(os.path.join(libs, "*openblas*.so*")):
        lib = ctypes.CDLL(path)
        for name in ("scipy_openblas_get_num_threads64_", "openblas_get_num_threads"):
            if hasattr(lib, name):
                return getattr(lib, name)()
    return None


def write_csv(path, ks):
    with open(path, "w") as f:
        f.write("N,w,k\n")
        idx = 0
        for n in NS:
            for w in WS:
                f.write(f"{n},{w!r},{ks[idx]}\n")
                idx += 1


def read_csv(path):
    keys, ks = [], []
    with open(path) as f:
        if f.readline().strip() != "N,w,k":
            sys.exit(f"{path}: header is not N,w,k")
        for line in f:
            n, w, k = line.strip().split(",")
            keys.append((int(n), float(w)))
            ks.append(int(k))
    return keys, ks


def compare(rust_path, numpy_path):
    grid = [(n, w) for n in NS for w in WS]
    rust_keys, rust_k = read_csv(rust_path)
    numpy_keys, numpy_k = read_csv(numpy_path)
    for path, keys in ((rust_path, rust_keys), (numpy_path, numpy_keys)):
        if keys != grid:
            sys.exit(f"{path}: not the grid N = 3..250 x 200 w in grid order (N outer, w inner)")
    diff = [i for i in range(len(grid)) if rust_k[i] != numpy_k[i]]
    print(f"compare {rust_path} vs {numpy_path}: {len(grid)} points, {len(diff)} differ")
    worst = 0.0
    for i in diff:
        n, w = grid[i]
        a = np.abs(mu_from_rows(*rows(n, w)))
        ka, kb = rust_k[i], numpy_k[i]
        gap = abs(a[ka] - a[kb]) / max(a[ka], a[kb])
        worst = max(worst, gap)
        print(f"  N={n} w={w!r}: Rust k={ka}, NumPy k={kb}, |mu| {a[ka]:.17e} vs {a[kb]:.17e}, "
              f"relative gap {gap:.1e}")
    if diff:
        verdict = "ties (gap <= 1e-12)" if worst <= 1e-12 else "NOT ties"
        print(f"compare: largest relative gap between the two modes {worst:.1e}: {verdict}")
        return 0 if worst <= 1e-12 else 1
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="/tmp/numpy_fig10.csv", help="CSV map N,w,k (written, or read by --compare)")
    ap.add_argument("--compare", metavar="PATH", help="compare the Rust map at PATH with --out; times nothing")
    args = ap.parse_args()
    if args.compare:
        return compare(args.compare, args.out)

    points = len(NS) * len(WS)
    print(f"numpy {np.__version__}, OpenBLAS threads {blas_threads()}, cpu_count {os.cpu_count()}, "
          f"{points} points")
    results = {}
    for name, run in (
        ("dense", lambda: run_pointwise(point_dense)),
        ("rows", lambda: run_pointwise(point_rows)),
        ("batched", run_batched),
    ):
        seconds, ks, mus = run()
        results[name] = (ks, mus)
        print(f"numpy_{name}_seconds {seconds:.6f} per_point_us {seconds / points * 1e6:.3f}", flush=True)
    ks_dense, mu_dense = results["dense"]
    status = 0
    for name in ("rows", "batched"):
        ks, mus = results[name]
        differ = np.flatnonzero(ks != ks_dense)
        rel = np.max(np.abs(mus - mu_dense) / mu_dense)
        print(f"agreement dense vs {name}: {len(differ)} differing points, "
              f"max relative difference of |mu_k*| {rel:.1e}")
        for i in differ:
            n, w = NS[i // len(WS)], WS[i % len(WS)]
            print(f"  N={n} w={w!r}: dense k={ks_dense[i]}, {name} k={ks[i]}")
        status |= len(differ) > 0
    write_csv(args.out, ks_dense)
    print(f"wrote {args.out}")
    return int(status)


if __name__ == "__main__":
    sys.exit(main())
