"""The building blocks against references derived here from the physics, not from the Rust
code: the closed forms of V and G written out entrywise, and v(ε), q(ε) and D(ε) from the
force balance and the friction power integrated segment by segment (3-point Gauss–Legendre,
exact for the quadratic integrand). Tolerances: a few ulps of the entries' scale times the
number of terms summed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import peristalsis

EPS = np.finfo(float).eps


def v_reference(n: int, length: float, p: float) -> np.ndarray:
    v = np.zeros((n, n))
    for i in range(1, n + 1):
        for j in range(i + 1, n + 1):
            v[i - 1, j - 1] = length * (p - 1) * (n + i - j) / (2 * n * n)
            v[j - 1, i - 1] = -v[i - 1, j - 1]
    return v


def g_reference(n: int, length: float, w: float) -> np.ndarray:
    g = np.zeros((n, n))
    l3 = length**3
    for i in range(1, n + 1):
        g[i - 1, i - 1] = l3 / (12 * n) * (4 * n * (3 * i - 2) - 3 * (2 * i - 1) ** 2) + w
        for j in range(i + 1, n + 1):
            g[i - 1, j - 1] = g[j - 1, i - 1] = l3 / (4 * n) * (2 * i - 1) * (2 * (n - j) + 1)
    return g


GAUSS = (np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)]), np.array([5 / 9, 8 / 9, 5 / 9]))


def segment_integrals(eps, rate, length, p, force=0.0, mu=1.0):
    """ẋ0 from the force balance μ Σ_n w_n ∫_0^L (ẋ0 + ṡ) dξ = F, w_n = (1+ε_n)^(1−p),
    ṡ = L Σ_{j<n} ε̇_j + ξ ε̇_n; then the friction power Σ_n w_n ∫_0^L (ẋ0 + ṡ)² dξ."""
    x, wq = GAUSS
    xi = 0.5 * length * (x + 1)
    wq = 0.5 * length * wq
    w = (1 + np.asarray(eps)) ** (1 - p)
    s_before = length * np.concatenate([[0.0], np.cumsum(rate)[:-1]])
    drift = sum(w[k] * np.sum(wq * (s_before[k] + xi * rate[k])) for k in range(len(eps)))
    x0dot = (force / mu - drift) / (length * w.sum())
    power = sum(w[k] * np.sum(wq * (x0dot + s_before[k] + xi * rate[k]) ** 2) for k in range(len(eps)))
    return x0dot, power


@pytest.mark.parametrize("n,length,p", [(2, 1.0, 100), (7, 0.5, 3.5), (40, 2.0, 0.0)])
def test_v_matrix_is_the_closed_form(n, length, p):
    v = peristalsis.v_matrix(n, length, p)
    assert v.dtype == np.float64 and v.shape == (n, n) and v.flags.c_contiguous
    ref = v_reference(n, length, p)
    assert np.max(np.abs(v - ref)) <= 4 * EPS * np.max(np.abs(ref))


@pytest.mark.parametrize("n,length,w", [(2, 1.0, 1.0), (9, 0.5, 0.0), (30, 2.0, 10.0)])
def test_g_matrix_is_the_closed_form_and_d_at_zero(n, length, w):
    g = peristalsis.g_matrix(n, length, w)
    assert g.dtype == np.float64 and g.shape == (n, n)
    ref = g_reference(n, length, w)
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(g - ref)) <= 8 * EPS * scale
    d0 = peristalsis.dissipation_matrix(np.zeros(n), length, 100)
    assert np.max(np.abs(d0 + w * np.eye(n) - g)) <= 8 * n * EPS * scale


@pytest.mark.parametrize("p", [0.0, 4.0, 20.0, math.inf])
def test_velocity_coefficients_balance_the_forces(p):
    rng = np.random.default_rng(5)
    n, length, mu = 11, 0.7, 2.5
    eps = rng.uniform(-0.3, 0.3, n)
    v, q = peristalsis.velocity_coefficients(eps, length, p, mu=mu)
    assert v.dtype == np.float64 and v.shape == (n,)
    if math.isinf(p):
        # the limit: only the most contracted segment grips (weights → its indicator)
        k = int(np.argmin(eps))
        rate = rng.normal(size=n)
        assert v @ rate == pytest.approx(-length * (np.sum(rate[:k]) + 0.5 * rate[k]), rel=1e-14)
        # and the grip holds any finite force: q = 1/(μL Σ(1+ε)^(1−p)) → 0
        assert q == 0.0
        return
    for _ in range(3):
        rate = rng.normal(size=n)
        x0dot, _ = segment_integrals(eps, rate, length, p)
        assert v @ rate == pytest.approx(x0dot, rel=1e-12, abs=1e-14)
    force = 0.3
    x0dot_f, _ = segment_integrals(eps, np.zeros(n), length, p, force=force, mu=mu)
    assert q * force == pytest.approx(x0dot_f, rel=1e-12)


def test_v_is_the_skew_part_of_the_jacobian_of_v():
    n, length, p, h = 6, 1.0, 7.0, 1e-6
    jac = np.zeros((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        jac[:, k] = (peristalsis.velocity_coefficients(e, length, p)[0]
                     - peristalsis.velocity_coefficients(-e, length, p)[0]) / (2 * h)
    skew = 0.5 * (jac - jac.T)
    v = peristalsis.v_matrix(n, length, p)
    # central differences: O(h²) truncation (~1e-12 here) plus rounding ~eps/h
    assert np.max(np.abs(skew - v)) <= 1e-8 * np.max(np.abs(v))


@pytest.mark.parametrize("p", [0.5, 4.0, 30.0])
def test_dissipation_matrix_is_the_friction_power(p):
    rng = np.random.default_rng(11)
    n, length = 9, 1.3
    eps = rng.uniform(-0.4, 0.4, n)
    d = peristalsis.dissipation_matrix(eps, length, p)
    assert d.shape == (n, n) and np.array_equal(d, d.T)
    assert np.min(np.linalg.eigvalsh(d)) > -1e-12 * np.max(np.abs(d))
    for _ in range(3):
        rate = rng.normal(size=n)
        _, power = segment_integrals(eps, rate, length, p)
        assert rate @ d @ rate == pytest.approx(power, rel=1e-11)


def test_inputs_may_be_lists_or_other_dtypes():
    a = peristalsis.dissipation_matrix([0.1, -0.2, 0.05], 1.0, 3)
    b = peristalsis.dissipation_matrix(np.array([0.1, -0.2, 0.05]), 1.0, 3.0)
    assert np.array_equal(a, b)
    with pytest.raises(peristalsis.Error, match="overflow"):
        peristalsis.dissipation_matrix([0.1, -0.2], 1.0, "inf")  # D(ε) has no p = ∞ limit
    v1, q1 = peristalsis.velocity_coefficients((0.1, 0.0), 1.0, 2)
    assert isinstance(q1, float) and v1.shape == (2,)
