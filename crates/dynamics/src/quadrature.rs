//! Gauss–Legendre quadrature, fixed and adaptive, for vector-valued integrands.
//!
//! Hand-written rather than taken from a crate because the crawler integrals need three things
//! together that the available quadrature crates do not offer: vector-valued integrands (the
//! drag `∫w` and the thrust `∫w ṡ` share every evaluation, eq. 5), a caller-given partition
//! (jumps of the square wave, the stationary points where the normalised weight peaks), and
//! geometric grading toward those points (for `p → ∞` the weight `(1+ε)^{1−p}` becomes a peak
//! of width `O(p^{−1/2})` that a uniform start would miss entirely).
//!
//! Nodes and weights are computed by Newton's method on the Legendre recurrence (no tabulated
//! constants) and checked against exact polynomial integrals in the tests.

use crate::DynamicsError;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// An `n`-point Gauss–Legendre rule on `[−1, 1]`.
#[derive(Debug, Clone)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The `n`-point rule (`n ≥ 1`), exact for polynomials of degree `2n − 1`.
    pub fn new(n: usize) -> Self {
        assert!(n >= 1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n.div_ceil(2) {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            dp = if d != 0.0 { d } else { dp };
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        if n % 2 == 1 {
            nodes[n / 2] = 0.0;
        }
        Self { nodes, weights }
    }

    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// `∫_a^b f` and `∫_a^b |f|` (componentwise) by this rule.
    pub fn integrate<const D: usize>(
        &self,
        f: &mut impl FnMut(f64) -> [f64; D],
        a: f64,
        b: f64,
    ) -> ([f64; D], [f64; D]) {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let mut acc = [0.0; D];
        let mut abs = [0.0; D];
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            let v = f(mid + half * x);
            for c in 0..D {
                acc[c] += w * v[c];
                abs[c] += w * v[c].abs();
            }
        }
        for c in 0..D {
            acc[c] *= half;
            abs[c] *= half.abs();
        }
        (acc, abs)
    }
}

/// `(P_n(x), P_n'(x))` by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// Globally adaptive composite Gauss–Legendre quadrature (15 points per panel), in the manner
/// of QUADPACK's QAG: each panel's error is estimated by comparing the rule on the panel with
/// the rule on its two halves (the halves are kept as the value), and the panel with the
/// largest error is bisected until the summed error meets the tolerance. The tolerance is
/// relative to `∫|f|` per component, with a floor at the noise level of the integrand
/// (`50 · noise · ∫|f|`, `noise` being its relative rounding error), so a noisy integrand
/// stops at its attainable accuracy instead of subdividing forever.
#[derive(Debug, Clone)]
pub struct Adaptive {
    rule: GaussLegendre,
    /// Relative tolerance with respect to `∫|f|` (componentwise).
    pub rel_tol: f64,
    /// Absolute floor.
    pub abs_tol: f64,
    /// Maximum number of panels.
    pub max_panels: usize,
    /// Relative rounding noise of the integrand values (default `f64::EPSILON`).
    pub noise: f64,
}

struct Panel<const D: usize> {
    a: f64,
    b: f64,
    value: [f64; D],
    err: [f64; D],
    /// max over components of err / tol
    key: f64,
    left: [f64; D],
    right: [f64; D],
}

impl<const D: usize> PartialEq for Panel<D> {
    fn eq(&self, other: &Self) -> bool {
        self.key.total_cmp(&other.key) == Ordering::Equal
    }
}
impl<const D: usize> Eq for Panel<D> {}
impl<const D: usize> PartialOrd for Panel<D> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<const D: usize> Ord for Panel<D> {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key.total_cmp(&other.key)
    }
}

impl Adaptive {
    pub fn new(rel_tol: f64) -> Self {
        Self {
            rule: GaussLegendre::new(15),
            rel_tol,
            abs_tol: 1e-300,
            max_panels: 50_000,
            noise: f64::EPSILON,
        }
    }

    fn panel<const D: usize>(
        &self,
        f: &mut impl FnMut(f64) -> [f64; D],
        a: f64,
        b: f64,
        whole: [f64; D],
        tol: &[f64; D],
    ) -> Result<Panel<D>, DynamicsError> {
        let m = 0.5 * (a + b);
        let (l, _) = self.rule.integrate(f, a, m);
        let (r, _) = self.rule.integrate(f, m, b);
        let mut value = [0.0; D];
        let mut err = [0.0; D];
        let mut key: f64 = 0.0;
        for c in 0..D {
            value[c] = l[c] + r[c];
            err[c] = (value[c] - whole[c]).abs();
            if !err[c].is_finite() {
                return Err(DynamicsError::NonFinite {
                    what: "quadrature integrand",
                    at: m,
                });
            }
            key = key.max(err[c] / tol[c]);
        }
        if !(m > a && m < b) {
            key = 0.0; // cannot be split further in floating point
        }
        Ok(Panel {
            a,
            b,
            value,
            err,
            key,
            left: l,
            right: r,
        })
    }

    /// `∫_{points[0]}^{points[last]} f`, the partition `points` being sorted. With
    /// `grade = Some(levels)` every listed point gets geometrically graded panels
    /// (`h/2, h/4, …, h/2^levels` of the adjacent interval) before adaptation.
    pub fn integrate<const D: usize>(
        &self,
        f: &mut impl FnMut(f64) -> [f64; D],
        points: &[f64],
        grade: Option<usize>,
    ) -> Result<[f64; D], DynamicsError> {
        let mut cuts: Vec<(f64, f64)> = Vec::new();
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            if !(b > a) {
                continue;
            }
            match grade {
                None | Some(0) => cuts.push((a, b)),
                Some(levels) => {
                    // a, a+h/2^L, ..., a+h/2, [middle], b-h/2, ..., b-h/2^L, b  with h = (b-a)/2
                    let h = 0.5 * (b - a);
                    let mut xs = vec![a];
                    for k in (1..=levels).rev() {
                        xs.push(a + h * 0.5f64.powi(k as i32));
                    }
                    xs.push(a + h);
                    for k in 1..=levels {
                        xs.push(b - h * 0.5f64.powi(k as i32));
                    }
                    xs.push(b);
                    for c in xs.windows(2) {
                        if c[1] > c[0] {
                            cuts.push((c[0], c[1]));
                        }
                    }
                }
            }
        }
        if cuts.is_empty() {
            return Ok([0.0; D]);
        }
        let first: Vec<([f64; D], [f64; D])> = cuts
            .iter()
            .map(|&(a, b)| self.rule.integrate(f, a, b))
            .collect();
        let mut scale = [0.0; D];
        for (_, abs) in &first {
            for c in 0..D {
                scale[c] += abs[c];
            }
        }
        let mut tol = [0.0; D];
        let mut floor = [0.0; D];
        for c in 0..D {
            tol[c] = (self.rel_tol * scale[c]).max(self.abs_tol);
            floor[c] = 50.0 * self.noise.max(f64::EPSILON) * scale[c];
        }
        let mut heap: BinaryHeap<Panel<D>> = BinaryHeap::with_capacity(cuts.len() * 2);
        let mut total_err = [0.0; D];
        for (&(a, b), (whole, _)) in cuts.iter().zip(first) {
            let p = self.panel(f, a, b, whole, &tol)?;
            for c in 0..D {
                total_err[c] += p.err[c];
            }
            heap.push(p);
        }
        loop {
            if (0..D).all(|c| total_err[c] <= tol[c].max(floor[c])) {
                break;
            }
            if heap.len() >= self.max_panels {
                let (a, b) = heap
                    .peek()
                    .map(|p| (p.a, p.b))
                    .unwrap_or((points[0], points[points.len() - 1]));
                return Err(DynamicsError::QuadratureNotConverged { a, b });
            }
            let worst = heap.pop().expect("at least one panel");
            if worst.key == 0.0 {
                heap.push(worst);
                break; // every panel is at floating-point resolution
            }
            let m = 0.5 * (worst.a + worst.b);
            // the halves of the parent are the "whole" of the children
            let l = self.panel(f, worst.a, m, worst.left, &tol)?;
            let r = self.panel(f, m, worst.b, worst.right, &tol)?;
            for c in 0..D {
                total_err[c] += l.err[c] + r.err[c] - worst.err[c];
            }
            heap.push(l);
            heap.push(r);
        }
        let panels = heap.into_vec();
        let mut total = [0.0; D];
        for p in &panels {
            for c in 0..D {
                total[c] += p.value[c];
            }
        }
        Ok(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_are_exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in [1, 2, 5, 15, 20] {
            let gl = GaussLegendre::new(n);
            for deg in 0..(2 * n) {
                let (v, _) = gl.integrate(&mut |x: f64| [x.powi(deg as i32)], 0.0, 1.0);
                let exact = 1.0 / (deg as f64 + 1.0);
                assert!(
                    (v[0] - exact).abs() < 1e-14,
                    "n={n} deg={deg}: {} vs {exact}",
                    v[0]
                );
            }
        }
    }

    #[test]
    fn adaptive_resolves_a_narrow_peak_at_a_graded_point() {
        // ∫_0^1 exp(−(x−0.3)²/(2σ²)) with σ = 1e−5: √(2π)σ to relative 1e−13
        let sigma = 1e-5;
        let q = Adaptive::new(1e-14);
        let mut f = |x: f64| [(-(x - 0.3) * (x - 0.3) / (2.0 * sigma * sigma)).exp()];
        let v = q.integrate(&mut f, &[0.0, 0.3, 1.0], Some(20)).unwrap();
        let exact = (2.0 * std::f64::consts::PI).sqrt() * sigma;
        assert!((v[0] / exact - 1.0).abs() < 1e-12, "{}", v[0] / exact - 1.0);
    }

    #[test]
    fn adaptive_handles_a_kink() {
        let q = Adaptive::new(1e-13);
        let v = q
            .integrate(&mut |x: f64| [(x - 0.37).abs()], &[0.0, 1.0], None)
            .unwrap();
        let exact = 0.5 * (0.37f64 * 0.37 + 0.63 * 0.63);
        assert!((v[0] - exact).abs() < 1e-12);
    }
}
