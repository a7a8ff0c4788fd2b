"""Baseline for benches/structured.rs: the structured O(N log N) optimal-gait solver of
crates/optim/src/structured/ written in NumPy, step for step, and the dense SciPy solve.

The pencil (iV, G), G = D(0) + w I, of the N-segment crawler (A = 0, B = G; p = 100, L = 1,
w = 1) in u-coordinates is circulant plus a rank-2 edge correction. In Fourier modes,
F^H (iV_u - s G_u) F = D(s) + W Gamma W^H with D real diagonal (closed-form mode eigenvalues),
W = [x, e], x = F^H(i a - s g), e = F^H e_{N-1}. The number of eigenvalues above s is
#{k not in Z : d_k(s) > 0} + pi(S(s)) - 1 with the small capacitance matrix
S = -Gamma^-1 - W^H D~^-1 W (Haynsworth inertia additivity; Z = the vanishing diagonal entries,
k = 0 included, moved into the low-rank part). As in the Rust code:
- count_above(s): the pair kernel of the Rust count, paired k <-> N - k: with rho = |i v/m|,
  w = 1/m, c = Re(e)/m stored, one reciprocal y = 1/((rho - |s|)(rho + |s|)) per pair and
  three dot products, the sums of S following by exact identities, and c y summed as
  A w y + B y where c = A w + B is well conditioned (--termwise-count: the previous count, four
  terms per mode formed one by one); the diagonal d_k = m_k (r_k - s) everywhere, as in Rust;
- bisection on the count for the top two eigenvalues (an upper bound doubled from the periodic
  estimate, brackets shared between the two bisections, stop at 2 eps relative): the shifts of
  the Rust solver, which runs the two bisections together, two counts per pass over the modes;
- eigenvector from the kernel of S(lambda) and one inverse FFT, e = J u, e^H G e = 1 (one
  addition: the kernel vector of LAPACK's eigh is refined by two steps of inverse iteration on
  the small S, see StructuredPencil.eigenvector; --plain-kernel leaves it out);
- the Rayleigh quotient of z in Fourier coordinates (diagonal plus the rank-2 edge terms) as
  lambda, and the residual |iVe - lambda Ge| / (|V|_F |e|) with O(N) prefix-sum products;
- the gait of the eigenvector (moduli, phases, IPD fit), as GaitProblem::solve_with does (the
  IPD error from a_n conj(a_1)/|a_1|; NumPy's vectorised np.angle and np.exp where Rust has its
  own vectorised atan2 and tables of phasors).

Timed (best of several runs, one core) at N = 1e3, 1e4, 1e5, 1e6; prints
`numpy_structured_n{N} seconds lambda ...` (the gait), then `numpy_pencil_n{N} seconds` (the
eigenpair alone, as the Rust bench `pencil/N`) and `numpy_count_n{N} seconds` (one count_above
at a shift just above lambda_1, as `count/N`); the first line has the Fourier Rayleigh
quotient (lambda, what the Rust solver returns), the bisected eigenvalue, the second one, and
(not timed) the epsilon-space quotient e^H iVe / e^H Ge of the same vector in float64
(rq_eps_space) and in extended precision (rq_longdouble). Then
scipy.linalg.eigh(1j*V, G) at N = 1000 with the matrices of benches/scipy_gait.py (imported
from it), best of 3, in a child process with OpenBLAS on both cores.

Usage: python3 benches/numpy_structured.py [--rust FILE] [--sizes N,N,...] [--no-scipy]
       [--plain-kernel] [--termwise-count]
With --rust FILE (the stderr of `cargo bench --bench structured`, lines
`structured: N=... lambda=... bisected=...`) the Rust eigenvalues are compared with NumPy's."""
import argparse
import os
import re
import subprocess
import sys
import time

# The structured solver runs on one core, like the Rust bench: OpenBLAS' threaded dot products
# are no faster on vectors of 1e6 and 10x slower when another process holds a core. The dense
# SciPy baseline runs in a child process with OpenBLAS' default threads (both cores), as in
# benches/README.md.
if os.environ.get("NUMPY_STRUCTURED_SCIPY") != "1":
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

EPS = np.finfo(float).eps
TINY = np.finfo(float).tiny
DEGENERACY_TOLERANCE = 1e-13


class StructuredPencil:
    """The pencil (iV, G) in Fourier/low-rank form (crates/optim/src/structured/mod.rs)."""

    def __init__(self, n, length=1.0, p=100.0, w=1.0, refine_kernel=True, termwise=False):
        if n < 2:
            raise ValueError("N >= 2")
        self.n, self.length, self.w = n, length, w
        self.refine_kernel = refine_kernel
        self.termwise = termwise
        nf, l = float(n), length
        l2 = l * l
        k = np.arange(n)
        th = 2.0 * np.pi * k / nf
        # mode eigenvalues of iV_u* and G_u*, closed forms (crate::periodic::mode_closed_forms)
        s2 = np.sin(0.5 * th) ** 2
        dv = -(p - 1.0) * np.sin(th) / (nf * l)
        dm = l * (1.0 - 2.0 / 3.0 * s2) + 4.0 * w * s2 / l2
        dv[0] = dm[0] = 0.0
        self.dv, self.dm = dv, dm
        # edge vectors a = (s/L^2)(N e0 - 1), g = beta 1 + (g0 - beta) e0 + (g_{N-1} - beta) e_{N-1}
        s_v = l * (p - 1.0) / (2.0 * nf * nf)
        beta = l / (2.0 * nf)
        g0 = (l**3 * (3.0 - nf) / (6.0 * nf) + w) / l2
        glast = (l**3 * (9.0 - 4.0 * nf) / (24.0 * nf) - 0.5 * w) / l2
        sq = np.sqrt(nf)
        # their unitary DFTs in closed form
        self.e_hat = (np.cos(th) + 1j * np.sin(th)) / sq
        self.a_hat = np.full(n, s_v * sq / l2, dtype=complex)
        self.a_hat[0] = 0.0
        self.g_hat = self.e_hat * (glast - beta) + (g0 - beta) / sq
        self.g_hat[0] += beta * sq
        self.v_scale = s_v
        self.dv_max = np.abs(dv).max()
        self.dm_max = np.abs(dm).max()
        self.a_c, self.g_c0, self.g_c1 = s_v * sq / l2, (g0 - beta) / sq, glast - beta
        self.g_k0 = beta * sq
        self.cv = -(p - 1.0) / (nf * l)
        # the modes of the count, paired as in count_above: k = 1..half, then N - k (conj ê,
        # -i v̂_k, the same m̂_k), then N/2 for even N
        half = (n - 1) // 2
        kk = np.arange(1, half + 1)
        er, ei = self.e_hat.real[kk], self.e_hat.imag[kk]
        cdv = dv[kk]
        idx = [kk, n - kk]
        c_er, c_ei, c_dv, c_dm = [er, er], [ei, -ei], [cdv, -cdv], [dm[kk], dm[kk]]
        if n % 2 == 0:
            h = np.array([n // 2])
            idx.append(h)
            c_er.append(self.e_hat.real[h])
            c_ei.append(self.e_hat.imag[h])
            c_dv.append(dv[h])
            c_dm.append(dm[h])
        self.c_k = np.concatenate(idx)
        self.c_er, self.c_ei = np.concatenate(c_er), np.concatenate(c_ei)
        self.c_dv, self.c_dm = np.concatenate(c_dv), np.concatenate(c_dm)
        # r of the paired modes (r_{N-k} = -r_k), the diagonal being m (r - sigma)
        self.c_r = np.divide(self.c_dv, self.c_dm, out=np.zeros_like(self.c_dv),
                             where=self.c_dm > 0.0)
        # x = i â − σ ĝ = −σ c1 + i (a_c − σ c2) with c1 = ĝ⁰ + ĝ¹ Re ê, c2 = ĝ¹ Im ê
        self.c_c1 = self.g_c0 + self.g_c1 * self.c_er
        self.c_c2 = self.g_c1 * self.c_ei
        # the diagonal of every count and eigenvector, d_k = m_k (r_k - sigma) with
        # r_k = i v_k / m_k (0 at k = 0), as in the Rust code
        self.r = np.divide(dv, dm, out=np.zeros(n), where=dm > 0.0)
        # the pair kernel of count_above (the Rust count): the stored modes k = 1..half and the
        # sigma-free factors of its three sums, rho = |r|, w = 1/m, c = Re(e)/m
        self.p_rho = np.abs(self.r[kk])
        self.p_w = 1.0 / dm[kk]
        self.p_c = er / dm[kk]
        # c = Re(e)/m is affine in w = 1/m (m = c0 + c1 sin^2(th/2), sqrt(N) Re e = 1 - 2 sin^2):
        # c = A w + B, so the kernel sums y instead of c y where that is well conditioned
        c0, c1 = l, 4.0 * w / l2 - 2.0 / 3.0 * l
        with np.errstate(divide="ignore", invalid="ignore"):
            fa, fb = (1.0 + 2.0 * c0 / c1) / sq, -2.0 / c1 / sq
        ok = np.isfinite(fa) and np.isfinite(fb) and bool(
            np.all(abs(fa) * self.p_w + abs(fb) <= 8.0 * self.p_w / sq))
        self.p_affine = (fa, fb) if ok else None
        self.cvsq = self.cv * sq

    def _delta_tol(self, sigma):
        scale = self.dv_max + abs(sigma) * self.dm_max
        return (scale if scale > 0.0 else 1.0), 1e-13 * scale

    def _border(self, s, z, x_of, sigma, delta):
        """The rows/columns of S for the singular set Z."""
        for c, k in enumerate(z):
            xk = x_of(k)
            s[0, 2 + c] = -np.conj(xk) / delta
            s[2 + c, 0] = np.conj(s[0, 2 + c])
            s[1, 2 + c] = -np.conj(self.e_hat[k]) / delta
            s[2 + c, 1] = np.conj(s[1, 2 + c])
            dk = self.dm[k] * (self.r[k] - sigma)
            s[2 + c, 2 + c] = 1.0 / (delta - dk) - 1.0 / delta

    def _x(self, k, sigma):
        return 1j * self.a_hat[k] - self.g_hat[k] * sigma

    def count_above(self, sigma):
        """Number of eigenvalues of the pencil greater than sigma, in O(N): the pair kernel of
        the Rust count (StructuredPencil::count_above). Per pair (k, N - k),
        d_k d_{N-k} = -m^2 x with x = (rho - |sigma|)(rho + |sigma|), y = 1/x, the pair's terms
        of S(sigma) are combinations of w y, rho^2 y and c y (structured/mod.rs module docs), so the
        pass is three dot products; shifts on a zero of the diagonal (or of an extreme scale)
        take the term-by-term pass."""
        if self.termwise:
            return self.count_termwise(sigma)
        n = self.n
        delta, tol = self._delta_tol(sigma)
        if not (1e-100 < delta < 1e100):
            return self.count_termwise(sigma)
        sa = abs(sigma)
        lo = self.p_rho - sa
        # |d| = m |rho - |sigma|| for the smaller of the pair
        if n > 2 and (np.abs(lo) - tol * self.p_w).min() <= 0.0:
            return self.count_termwise(sigma)
        x = lo * (self.p_rho + sa)
        neg = int(np.count_nonzero(x < 0.0))
        pairs = len(x)
        pos = pairs + neg if sigma < 0.0 else pairs - neg
        y = 1.0 / x
        c, a, g0, g1, nf = self.cvsq, self.a_c, self.g_c0, self.g_c1, float(n)
        tdm = np.dot(y, self.p_w)
        if self.p_affine is not None:
            trdm = self.p_affine[0] * tdm + self.p_affine[1] * y.sum()
        else:
            trdm = np.dot(y, self.p_c)
        te2 = np.dot(y, self.p_rho * self.p_rho) / (c * c)
        s2 = sigma * sigma
        k1 = s2 * (g0 * g0 + g1 * g1 / nf) + a * a
        q11 = 2.0 * sigma * (k1 * tdm + 2.0 * s2 * g0 * g1 * trdm - 2.0 * a * g1 * c * te2)
        q12r = 2.0 * (a * c * te2 - s2 * (g0 * trdm + g1 / nf * tdm))
        q12i = -2.0 * sigma * (c * g0 * te2 + a * trdm)
        inv_sum = 2.0 * sigma * tdm
        z = [0]
        if n % 2 == 0:
            h = n // 2
            d = self.dm[h] * (self.r[h] - sigma)
            if abs(d) <= tol:
                z.append(h)
                d = delta
            else:
                pos += int(d > 0.0)
            x = self._x(h, sigma)
            e = self.e_hat[h]
            q11 += abs(x) ** 2 / d
            ce = np.conj(x) * e / d
            q12r += ce.real
            q12i += ce.imag
            inv_sum += 1.0 / d
        return self._finish_count(sigma, delta, pos, z, q11, q12r, q12i, inv_sum)

    def count_termwise(self, sigma):
        """count_above term by term over all modes (the count before the pair kernel; what
        --termwise-count times)."""
        n = self.n
        delta, tol = self._delta_tol(sigma)
        d = self.c_dm * (self.c_r - sigma)
        zmask = np.abs(d) <= tol
        pos = int(np.count_nonzero(d > 0.0))
        if zmask.any():
            pos -= int(np.count_nonzero(zmask & (d > 0.0)))
            d = np.where(zmask, delta, d)
            z = [0] + sorted(self.c_k[zmask].tolist())
        else:
            z = [0]
        inv = 1.0 / d
        xr = -sigma * self.c_c1
        xi = self.a_c - sigma * self.c_c2
        er, ei = self.c_er, self.c_ei
        q11 = np.dot(xr * xr + xi * xi, inv)
        q12r = np.dot(xr * er + xi * ei, inv)
        q12i = np.dot(xr * ei - xi * er, inv)
        inv_sum = inv.sum()
        return self._finish_count(sigma, delta, pos, z, q11, q12r, q12i, inv_sum)

    def _finish_count(self, sigma, delta, pos, z, q11, q12r, q12i, inv_sum):
        """k = 0 (in Z with D~ = delta), S(sigma) and the count from the sums over k != 0."""
        n = self.n
        x0 = self._x(0, sigma)
        c = np.conj(x0) * self.e_hat[0] / delta
        q11 += abs(x0) ** 2 / delta
        q12r += c.real
        q12i += c.imag
        inv_sum += 1.0 / delta
        q22 = inv_sum / n
        m = 2 + len(z)
        s = np.zeros((m, m), dtype=complex)
        s[0, 0] = -q11
        s[0, 1] = -1.0 - q12r - 1j * q12i
        s[1, 0] = np.conj(s[0, 1])
        s[1, 1] = -q22
        self._border(s, z, lambda k: self._x(k, sigma), sigma, delta)
        p = int(np.count_nonzero(np.linalg.eigvalsh(s) > 0.0))
        if pos + p < 1:
            raise ArithmeticError(f"inconsistent inertia at sigma = {sigma}")
        return pos + p - 1

    def initial_counts(self, k, positive):
        """The counts the bisections start from, as StructuredPencil::initial_counts: the
        shifts r_(k+2) (a lower bound for the k eigenvalues) and r_(1), the largest distinct
        positive periodic mode eigenvalues of the stored pairs k = 1..N/2, then
        r_(1)(1 + 2^-40 16^j) until nothing lies above."""
        evaluated = [(0.0, positive)]
        want = k + 2
        half = self.n // 2
        r = np.abs(self.r[1:half + 1])
        r = r[r > 0.0]
        top = []
        if want <= 16 and r.size > 0:
            m = min(r.size, 4 * want)
            cand = np.partition(r, r.size - m)[r.size - m:]
            top = list(np.unique(cand)[::-1][:want])
        if top:
            r1 = float(top[0])
            if len(top) == want:
                lower = float(top[-1])
                evaluated.append((lower, self.count_above(lower)))
            evaluated.append((r1, self.count_above(r1)))
            offset = r1 * 2.0 ** -40
            for _ in range(400):
                hi = r1 + offset
                c = self.count_above(hi)
                evaluated.append((hi, c))
                if c == 0:
                    return evaluated
                offset *= 16.0
            raise OverflowError("the eigenvalue bracket")
        ok = self.dm[1:] > 0.0
        hi = max(float(np.abs(self.dv[1:][ok] / self.dm[1:][ok]).max(initial=0.0)), TINY)
        for _ in range(2000):
            c = self.count_above(hi)
            evaluated.append((hi, c))
            if c == 0:
                return evaluated
            hi *= 2.0
        raise OverflowError("the eigenvalue bracket")

    def largest_eigenvalues(self, k):
        """The k largest eigenvalues by bisection on count_above, as in the Rust code."""
        positive = self.count_above(0.0)
        if positive < k:
            raise ValueError("fewer positive eigenvalues than asked")
        evaluated = self.initial_counts(k, positive)
        out = []
        for j in range(1, k + 1):
            lo = max((s for s, c in evaluated if c >= j), default=-np.inf)
            hi = min((s for s, c in evaluated if c < j), default=np.inf)
            for _ in range(1100):
                mid = 0.5 * (lo + hi)
                if not (lo < mid < hi) or hi - lo <= 2.0 * EPS * hi:
                    break
                c = self.count_above(mid)
                evaluated.append((mid, c))
                if c >= j:
                    lo = mid
                else:
                    hi = mid
            out.append(0.5 * (lo + hi))
        return out

    def eigenvector(self, lam):
        """The eigenvector at lam (epsilon-coordinates, e^H G e = 1)."""
        return self.to_strains(self.fourier_eigenvector(lam))

    def fourier_eigenvector(self, lam):
        """The eigenvector in Fourier coordinates of u (u = F z): z = -D~^-1 W y, S(lam) y = 0."""
        delta, tol = self._delta_tol(lam)
        d = self.dm * (self.r - lam)
        zmask = np.abs(d) <= tol
        zmask[0] = True
        d = np.where(zmask, delta, d)
        z = np.flatnonzero(zmask).tolist()
        x = 1j * self.a_hat - self.g_hat * lam
        inv = 1.0 / d
        m = 2 + len(z)
        s = np.zeros((m, m), dtype=complex)
        s[0, 0] = -np.dot(x.real**2 + x.imag**2, inv)
        s[0, 1] = -1.0 - np.dot(np.conj(x) * self.e_hat, inv)
        s[1, 0] = np.conj(s[0, 1])
        s[1, 1] = -np.dot(self.e_hat.real**2 + self.e_hat.imag**2, inv)
        self._border(s, z, lambda k: x[k], lam, delta)
        vals, vecs = np.linalg.eigh(s)
        y = vecs[:, int(np.argmin(np.abs(vals)))]
        if self.refine_kernel:
            # S has a second small eigenvalue (-5e-5 against |S| = 5e3 at N = 1000): LAPACK's
            # null vector is then off by eps |S| / 5e-5 ~ 1e-8, and e with it (residual 7e-11
            # at N = 1e5). Two steps of inverse iteration on S restore it to rounding.
            for _ in range(2):
                try:
                    y = np.linalg.solve(s, y)
                except np.linalg.LinAlgError:
                    break  # exactly singular: y is already the kernel
                y /= np.linalg.norm(y)
        wy = x * y[0] + self.e_hat * y[1]
        wy[z] += y[2:]
        return -wy * inv

    def to_strains(self, zk):
        """e = J F z, normalised e^H G e = 1 (the factors of F and J, sqrt(N)/N and 1/L, are
        left out: the normalisation removes them)."""
        u = np.fft.ifft(zk)
        e = np.diff(u, prepend=0.0)
        norm = np.vdot(e, self.apply_cost(e)).real
        if not norm > 0.0:
            raise ArithmeticError("the structured eigenvector vanished")
        return e / np.sqrt(norm)

    def apply_v(self, x, real=np.float64):
        """V x in O(N): V_ij = s (N + i - j) for i < j, skew-symmetric (in `real` precision)."""
        n = self.n
        j = np.arange(n, dtype=real)
        c0 = np.cumsum(x)
        c1 = np.cumsum(x * j)
        pre0, pre1 = c0 - x, c1 - x * j
        suf0, suf1 = c0[-1] - c0, c1[-1] - c1
        return ((suf0 * (n + j) - suf1) - (pre0 * (n - j) + pre1)) * real(self.v_scale)

    def apply_cost(self, x, real=np.float64):
        """G x in O(N): G_ij = c f(min) h(max) off the diagonal plus the diagonal."""
        n, l = self.n, real(self.length)
        i = np.arange(n, dtype=real)
        f = 2.0 * i + 1.0
        h = 2.0 * n - 2.0 * i - 1.0
        c = l**3 / (4 * n)
        xf, xh = np.cumsum(x * f), np.cumsum(x * h)
        pre = xf - x * f
        suf = xh[-1] - xh
        i1 = i + 1.0
        gdiag = l**3 / (12 * n) * (4 * n * (3 * i1 - 2) - 3 * (2 * i1 - 1) ** 2) + real(self.w)
        return (pre * h + suf * f) * c + x * gdiag

    def fourier_rayleigh_quotient(self, z):
        """The quotient in Fourier coordinates (what the solver returns): (sum i v_k |z_k|^2
        - 2 Im(conj(a^H z) e^H z)) / (sum m_k |z_k|^2 + 2 Re(conj(g^H z) e^H z)), with
        a^H z = a_c sum_{k>=1} z_k and g^H z = g0 sum z_k + g1 e^H z + beta sqrt(N) z_0."""
        w = z.real**2 + z.imag**2
        rest, pe = z[1:].sum(), np.vdot(self.e_hat, z)
        pa = self.a_c * rest
        pg = self.g_c0 * rest + self.g_c1 * pe + (self.g_c0 + self.g_k0) * z[0]
        num = np.dot(self.dv, w) - 2.0 * (np.conj(pa) * pe).imag
        den = np.dot(self.dm, w) + 2.0 * (np.conj(pg) * pe).real
        return num / den

    def rayleigh_quotient(self, e):
        """e^H iV e / e^H G e in epsilon-coordinates with the O(N) prefix-sum products (the
        solver's quotient before 2026-12-14; its rounding error grows like N^2)."""
        return np.vdot(e, 1j * self.apply_v(e)).real / np.vdot(e, self.apply_cost(e)).real

    def rayleigh_quotient_longdouble(self, e):
        """The same quotient with the products by V and G in x87 extended precision (64-bit
        mantissa): the rounding error of the float64 quotient, which grows like N^2 (the
        prefix sums of V e cancel to a result 1/N^2 of their size)."""
        x = e.astype(np.clongdouble)
        num = np.vdot(x, 1j * self.apply_v(x, np.longdouble)).real
        return float(num / np.vdot(x, self.apply_cost(x, np.longdouble)).real)

    def residual(self, lam, e):
        r = np.linalg.norm(1j * self.apply_v(e) - lam * self.apply_cost(e))
        nf = float(self.n)
        vf = abs(self.v_scale) * np.sqrt(2.0) * nf * (nf - 1.0) / 2.0
        return r / max(vf * np.linalg.norm(e), TINY)

    def largest_eigenpair(self):
        k = min(max(self.count_above(0.0), 1), 2)
        top = self.largest_eigenvalues(k)
        self.bisected = top
        lam = top[0]
        second = top[1] if len(top) > 1 else 0.0
        if not lam > 0.0:
            raise ArithmeticError("no motion")
        gap = (lam - second) / lam
        if gap <= DEGENERACY_TOLERANCE:
            raise ArithmeticError(f"degenerate top eigenspace: {lam} {second}")
        z = self.fourier_eigenvector(lam)
        rq = self.fourier_rayleigh_quotient(z)
        e = self.to_strains(z)
        if not abs(rq - lam) <= 1e-8 * abs(lam):
            raise ArithmeticError(f"bisection {lam}, Rayleigh quotient {rq}")
        return rq, e, second, gap, self.residual(rq, e)


def wrap(x):
    y = np.mod(x, 2.0 * np.pi)
    return np.where(y > np.pi, y - 2.0 * np.pi, y)


def gait(n, p=100.0, w=1.0, l=1.0, period=1.0, cost=1.0, refine_kernel=True, termwise=False):
    """The optimal gait for A = 0, B = G (GaitProblem::solve_with, structured)."""
    pencil = StructuredPencil(n, l, p, w, refine_kernel, termwise)
    lam, e, second, gap, residual = pencil.largest_eigenpair()
    alpha = np.sqrt(2.0 * cost / period) * period / (2.0 * np.pi)
    amp = np.conj(e) * alpha
    moduli = np.abs(amp)
    phases = wrap(np.angle(amp) - np.angle(amp[0]))
    steps = wrap(np.diff(phases))
    # IPD fit (eqs. 32-33): regression of the unwrapped phases on j = 1..N
    theta = np.concatenate(([0.0], np.cumsum(steps)))
    js = np.arange(1, n + 1, dtype=float)
    rho = moduli.mean()
    jc, tc = js - js.mean(), theta - theta.mean()
    sxx = np.dot(jc, jc)
    step = np.dot(jc, tc) / sxx if sxx > 0.0 else 0.0
    theta0 = theta.mean() - step * js.mean()
    fit = rho * np.exp(1j * (js * step + theta0))
    # rho_n e^{i theta_n} = a_n conj(a_1)/|a_1| (as GaitProblem::solve_with)
    here = amp * (np.conj(amp[0]) / max(moduli[0], TINY))
    rel = np.abs(here - fit) / np.maximum(moduli, TINY)
    return {
        "lambda": lam,
        "bisected": pencil.bisected[0],
        "second": second,
        "gap": gap,
        "residual": residual,
        "step": step,
        "max_relative_error": rel.max(),
        "pencil": pencil,
        "vector": e,
    }


def best_of(fn, runs):
    best, out = np.inf, None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rust", help="stderr of `cargo bench --bench structured` to compare lambda")
    ap.add_argument("--sizes", default="1000,10000,100000,1000000")
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--scipy-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--plain-kernel", action="store_true",
                    help="the capacitance kernel from LAPACK's eigh alone, as the Rust code does")
    ap.add_argument("--termwise-count", action="store_true",
                    help="count term by term over all modes (the count before the pair kernel)")
    args = ap.parse_args()
    if args.scipy_only:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        import scipy_gait  # V and G of the dense baseline, from benches/scipy_gait.py

        t, (lam, _) = best_of(lambda: scipy_gait.gait(1000), 3)
        print(f"scipy_eigh_n1000 {t:.6f} lambda {lam:.17e}", flush=True)
        return 0
    sizes = [int(s) for s in args.sizes.split(",")]
    lams, bis = {}, {}
    for n in sizes:
        runs = 3 if n >= 1_000_000 else 5 if n >= 100_000 else 10
        t, g = best_of(
            lambda: gait(n, refine_kernel=not args.plain_kernel, termwise=args.termwise_count),
            runs,
        )
        lams[n], bis[n] = g["lambda"], g["bisected"]
        rq64 = g["pencil"].rayleigh_quotient(g["vector"])
        rq80 = g["pencil"].rayleigh_quotient_longdouble(g["vector"])
        print(
            f"numpy_structured_n{n} {t:.6f} lambda {g['lambda']:.17e} bisected {g['bisected']:.17e} "
            f"second {g['second']:.17e} rq_eps_space {rq64:.17e} rq_longdouble {rq80:.17e} "
            f"residual {g['residual']:.3e} ipd_step {g['step']:.12f}",
            flush=True,
        )
        # the eigenpair alone, as benches/structured.rs `pencil/N` (gait() minus the gait)
        tp, _ = best_of(
            lambda: StructuredPencil(n, termwise=args.termwise_count).largest_eigenpair(), runs
        )
        print(f"numpy_pencil_n{n} {tp:.6f}", flush=True)
        # one count at the shift of benches/structured.rs `count/N` (just above lambda_1)
        pencil, sigma = g["pencil"], g["bisected"] * (1.0 + 1e-9)
        assert pencil.count_above(sigma) == 0
        tc, _ = best_of(lambda: pencil.count_above(sigma), 5 if n >= 1_000_000 else 20)
        print(f"numpy_count_n{n} {tc:.6f}", flush=True)
    if not args.no_scipy:
        env = dict(os.environ, NUMPY_STRUCTURED_SCIPY="1")
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            env.pop(var, None)
        out = subprocess.run(
            [sys.executable, os.path.abspath(__file__), "--scipy-only"],
            env=env, check=True, capture_output=True, text=True,
        ).stdout
        print(out, end="", flush=True)
        lam = float(out.split()[3])
        if 1000 in lams:
            print(f"numpy_vs_scipy_n1000 rel_diff {abs(lams[1000] - lam) / lam:.3e}")
    if args.rust:
        txt = open(args.rust).read()
        pat = r"structured: N=(\d+) lambda=(\S+) bisected=(\S+)"
        for m in re.finditer(pat, txt):
            n, lr, br = int(m.group(1)), float(m.group(2)), float(m.group(3))
            if n in lams:
                print(f"rust_vs_numpy_n{n} lambda rust {lr:.17e} numpy {lams[n]:.17e} "
                      f"rel_diff {abs(lr - lams[n]) / abs(lr):.3e}; bisected rust {br:.17e} "
                      f"numpy {bis[n]:.17e} rel_diff {abs(br - bis[n]) / abs(br):.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
