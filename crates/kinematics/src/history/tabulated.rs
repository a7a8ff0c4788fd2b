//! Tabulated (measured) strain histories, interpolated periodically (linear or periodic cubic
//! spline): construction and checks, evaluation, minima and grip switches piece by piece.

use super::{SegmentMinimum, StrainHistory, wrap};
use crate::envelope::{Crossing, Crossings, certified_sign_changes, time_resolution};
use crate::{KinematicsError, check_positive};

/// How a tabulated history is interpolated between samples (periodically in both cases).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise linear: `ε̇` is piecewise constant and jumps at the samples.
    Linear,
    /// Periodic cubic spline (C²): smooth `ε̇`; may overshoot noisy data slightly, and the
    /// admissibility check sees the overshoot.
    CubicSpline,
}

/// A tabulated strain history (a robot's measured strain log, columns `t, ε_1..ε_N`),
/// interpolated periodically with period `T`: the sample at `t_0 + T` is the one at `t_0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tabulated {
    t0: f64,
    /// sample times relative to t0, with the closing time T appended.
    times: Vec<f64>,
    /// values[n][j]: segment n at sample j (with the closing sample appended).
    values: Vec<Vec<f64>>,
    /// second derivatives of the spline, same layout (empty for linear).
    second: Vec<Vec<f64>>,
    period: f64,
    interpolation: Interpolation,
}

impl Tabulated {
    /// `times[j]` strictly increasing, `rows[j]` the `N` strains at `times[j]`. A final row at
    /// `t_0 + T` is accepted if it repeats the first row (within 1e-12) and is then dropped.
    /// Errors name the 0-based data row.
    pub fn new(
        times: Vec<f64>,
        rows: Vec<Vec<f64>>,
        period: f64,
        interpolation: Interpolation,
    ) -> Result<Self, KinematicsError> {
        check_positive("period", period)?;
        let bad = |row: usize, reason: String| KinematicsError::BadTable { row, reason };
        if times.len() != rows.len() {
            return Err(KinematicsError::LengthMismatch {
                what: "table rows",
                got: rows.len(),
                expected: times.len(),
            });
        }
        if times.is_empty() {
            return Err(bad(0, "the table has no data rows".into()));
        }
        let n = rows[0].len();
        if n == 0 {
            return Err(bad(
                0,
                "no strain columns (expected t, eps_1, .., eps_N)".into(),
            ));
        }
        for (j, (t, r)) in times.iter().zip(&rows).enumerate() {
            if !t.is_finite() {
                return Err(bad(j, format!("time {t} is not a finite number")));
            }
            if r.len() != n {
                return Err(bad(j, format!("{} strain values, expected {n}", r.len())));
            }
            if let Some(k) = r.iter().position(|x| !x.is_finite()) {
                return Err(bad(
                    j,
                    format!("strain eps_{} = {} is not finite", k + 1, r[k]),
                ));
            }
            if j > 0 && !(times[j] > times[j - 1]) {
                return Err(bad(
                    j,
                    format!(
                        "time {} does not increase (previous row has {})",
                        times[j],
                        times[j - 1]
                    ),
                ));
            }
        }
        let t0 = times[0];
        let mut m = times.len();
        let span = times[m - 1] - t0;
        if span > period * (1.0 + 1e-12) {
            return Err(bad(
                m - 1,
                format!(
                    "time {} lies beyond one period T = {period} after the first row (t = {t0})",
                    times[m - 1]
                ),
            ));
        }
        if m > 1 && (span - period).abs() <= 1e-12 * period {
            let same = rows[m - 1]
                .iter()
                .zip(&rows[0])
                .all(|(a, b)| (a - b).abs() <= 1e-12 * (1.0 + b.abs()));
            if !same {
                return Err(bad(
                    m - 1,
                    "the row at t0 + T must repeat the first row of a periodic history".into(),
                ));
            }
            m -= 1;
        }
        let min_rows = match interpolation {
            Interpolation::Linear => 2,
            Interpolation::CubicSpline => 3,
        };
        if m < min_rows {
            return Err(bad(
                m.saturating_sub(1),
                format!(
                    "{m} distinct samples per period; this interpolation needs at least {min_rows}"
                ),
            ));
        }
        let mut rel: Vec<f64> = times[..m].iter().map(|t| t - t0).collect();
        rel.push(period);
        // distinct times can round to one relative time (t0 large and negative), and the last
        // sample can round onto t0 + T: every interval must keep a positive length
        if let Some(j) = (1..=m).find(|&j| !(rel[j] > rel[j - 1])) {
            return Err(bad(
                j.min(m - 1),
                format!(
                    "time {} is too close to the {} (t0 = {t0}, T = {period}): the interval between them rounds to zero",
                    if j < m { times[j] } else { times[m - 1] },
                    if j < m {
                        "previous row"
                    } else {
                        "end of the period t0 + T"
                    }
                ),
            ));
        }
        let values: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let mut v: Vec<f64> = rows[..m].iter().map(|r| r[k]).collect();
                v.push(v[0]);
                v
            })
            .collect();
        let second: Vec<Vec<f64>> = match interpolation {
            Interpolation::Linear => Vec::new(),
            Interpolation::CubicSpline => values.iter().map(|v| periodic_spline(&rel, v)).collect(),
        };
        if let Some((j, k)) = overflowing_piece(&rel, &values, &second) {
            let h = rel[j + 1] - rel[j];
            // a long interval overflows the cubic's powers of the time, a short one the rates
            let why = if h > 1.0 {
                format!(
                    "the cubic spline's powers of the time overflow over this interval of length {h:e} (give the times in a larger unit, or use linear interpolation)"
                )
            } else {
                "the strains are too large for samples this close in time".to_string()
            };
            return Err(bad(
                j,
                format!(
                    "eps_{} between t = {} and the next sample: the interpolated strain or its rate overflows ({why})",
                    k + 1,
                    t0 + rel[j]
                ),
            ));
        }
        Ok(Self {
            t0,
            times: rel,
            values,
            second,
            period,
            interpolation,
        })
    }

    /// Locates `t` (absolute) in the table: interval index and position in it.
    fn locate(&self, t: f64) -> (usize, f64) {
        let tau = wrap(t - self.t0, self.period);
        let m = self.times.len() - 1;
        let j = match self.times.binary_search_by(|x| x.total_cmp(&tau)) {
            Ok(j) => j.min(m - 1),
            Err(j) => j.saturating_sub(1).min(m - 1),
        };
        (j, tau)
    }

    fn eval_piece(&self, k: usize, j: usize, tau: f64) -> (f64, f64) {
        let (ta, tb) = (self.times[j], self.times[j + 1]);
        let h = tb - ta;
        let (ya, yb) = (self.values[k][j], self.values[k][j + 1]);
        match self.interpolation {
            Interpolation::Linear => {
                // from the nearer sample: `ya + s (τ − ta)` alone cancels near `tb` when
                // |ya| ≫ |yb| (3e44 and 0.1 gave 0 at τ → tb, below both samples); from the
                // nearer end the value is exact at both samples and never leaves [ya, yb] by
                // more than one rounding of the larger sample
                let s = (yb - ya) / h;
                let v = if tau - ta <= tb - tau {
                    ya + s * (tau - ta)
                } else {
                    yb - s * (tb - tau)
                };
                (v, s)
            }
            Interpolation::CubicSpline => {
                let (ma, mb) = (self.second[k][j], self.second[k][j + 1]);
                let (a, b) = (tb - tau, tau - ta);
                let ca = ya / h - ma * h / 6.0;
                let cb = yb / h - mb * h / 6.0;
                let v = ma * a * a * a / (6.0 * h) + mb * b * b * b / (6.0 * h) + ca * a + cb * b;
                let d = -ma * a * a / (2.0 * h) + mb * b * b / (2.0 * h) - ca + cb;
                (v, d)
            }
        }
    }
}

/// The first piece `(interval j, segment k)` on which `eval_piece` could overflow: each term
/// it forms — `y/h`, the slope, `M h`, `M h²` and `M h³` — is bounded here, with a factor 16 of
/// headroom for the sums of a few of them. The data terms are checked on every piece before
/// the spline's (whose second derivatives spread an overflow over the whole period), so the
/// piece named is next to the offending sample. `None` when every piece is finite everywhere.
fn overflowing_piece(
    rel: &[f64],
    values: &[Vec<f64>],
    second: &[Vec<f64>],
) -> Option<(usize, usize)> {
    let pieces = rel.len() - 1;
    let h = |j: usize| rel[j + 1] - rel[j];
    let data = |j: usize, v: &[f64]| {
        let y = v[j].abs() + v[j + 1].abs();
        y + y / h(j)
    };
    let spline = |j: usize, m: &[f64]| {
        let mh = (m[j].abs() + m[j + 1].abs()) * h(j);
        mh + mh * h(j) + mh * h(j) * h(j)
    };
    let over = |b: f64| !(16.0 * b).is_finite();
    (0..pieces)
        .find_map(|j| {
            (0..values.len())
                .find(|&k| over(data(j, &values[k])))
                .map(|k| (j, k))
        })
        .or_else(|| {
            (0..pieces).find_map(|j| {
                (0..second.len())
                    .find(|&k| over(spline(j, &second[k])))
                    .map(|k| (j, k))
            })
        })
}

/// Second derivatives of the periodic cubic spline through `(x_j, y_j)`, `y_m = y_0`
/// (cyclic tridiagonal system, solved by the Sherman–Morrison form of the Thomas algorithm).
fn periodic_spline(x: &[f64], y: &[f64]) -> Vec<f64> {
    let m = x.len() - 1; // number of intervals = distinct samples
    let h: Vec<f64> = (0..m).map(|j| x[j + 1] - x[j]).collect();
    // equation i (i = 0..m-1): h_{i-1} M_{i-1} + 2(h_{i-1}+h_i) M_i + h_i M_{i+1} = rhs_i
    let hm = |i: usize| h[(i + m - 1) % m];
    let slope = |j: usize| (y[j + 1] - y[j]) / h[j];
    let sub: Vec<f64> = (0..m).map(hm).collect();
    let diag: Vec<f64> = (0..m).map(|i| 2.0 * (hm(i) + h[i])).collect();
    let sup: Vec<f64> = h.clone();
    let rhs: Vec<f64> = (0..m)
        .map(|i| 6.0 * (slope(i) - slope((i + m - 1) % m)))
        .collect();
    let mut sol = solve_cyclic(&sub, &diag, &sup, &rhs);
    sol.push(sol[0]);
    sol
}

/// Solves the cyclic tridiagonal system `sub_i x_{i−1} + diag_i x_i + sup_i x_{i+1} = r_i`
/// (indices mod m). Diagonally dominant here, so no pivoting is needed.
fn solve_cyclic(sub: &[f64], diag: &[f64], sup: &[f64], r: &[f64]) -> Vec<f64> {
    let m = diag.len();
    if m == 3 {
        // dense 3×3 (the corner entries coincide with the off-diagonals)
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            a[i][i] += diag[i];
            a[i][(i + 2) % 3] += sub[i];
            a[i][(i + 1) % 3] += sup[i];
        }
        return solve3(a, [r[0], r[1], r[2]]).to_vec();
    }
    let gamma = -diag[0];
    let (alpha, beta) = (sup[m - 1], sub[0]); // A[m-1][0], A[0][m-1]
    let mut d = diag.to_vec();
    d[0] -= gamma;
    d[m - 1] -= alpha * beta / gamma;
    let x = thomas(sub, &d, sup, r);
    let mut u = vec![0.0; m];
    u[0] = gamma;
    u[m - 1] = alpha;
    let z = thomas(sub, &d, sup, &u);
    let fact = (x[0] + beta * x[m - 1] / gamma) / (1.0 + z[0] + beta * z[m - 1] / gamma);
    x.iter().zip(&z).map(|(a, b)| a - fact * b).collect()
}

fn thomas(sub: &[f64], diag: &[f64], sup: &[f64], r: &[f64]) -> Vec<f64> {
    let m = diag.len();
    let mut c = vec![0.0; m];
    let mut d = vec![0.0; m];
    c[0] = sup[0] / diag[0];
    d[0] = r[0] / diag[0];
    for i in 1..m {
        let den = diag[i] - sub[i] * c[i - 1];
        c[i] = sup[i] / den;
        d[i] = (r[i] - sub[i] * d[i - 1]) / den;
    }
    let mut x = vec![0.0; m];
    x[m - 1] = d[m - 1];
    for i in (0..m - 1).rev() {
        x[i] = d[i] - c[i] * x[i + 1];
    }
    x
}

fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let piv = (col..3)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|k| a[i][k] * x[k]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

impl StrainHistory for Tabulated {
    fn segments(&self) -> usize {
        self.values.len()
    }
    fn period(&self) -> f64 {
        self.period
    }
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        let (j, tau) = self.locate(t);
        for k in 0..self.values.len() {
            let (v, d) = self.eval_piece(k, j, tau);
            strain[k] = v;
            rate[k] = d;
        }
    }
    fn minima(&self) -> Vec<SegmentMinimum> {
        let m = self.times.len() - 1;
        (0..self.values.len())
            .map(|k| {
                let mut best = SegmentMinimum {
                    value: f64::INFINITY,
                    time: 0.0,
                };
                let mut consider = |tau: f64, v: f64| {
                    if v < best.value {
                        best = SegmentMinimum {
                            value: v,
                            time: wrap(self.t0 + tau, self.period),
                        };
                    }
                };
                for j in 0..m {
                    consider(self.times[j], self.values[k][j]);
                    if self.interpolation == Interpolation::CubicSpline {
                        // stationary points of the cubic piece: S'(τ) = 0 is quadratic in b = τ − t_a
                        let (ta, tb) = (self.times[j], self.times[j + 1]);
                        let h = tb - ta;
                        let (ya, yb) = (self.values[k][j], self.values[k][j + 1]);
                        let (ma, mb) = (self.second[k][j], self.second[k][j + 1]);
                        // S'(b) = -ma (h-b)^2/(2h) + mb b^2/(2h) + (yb-ya)/h - (mb-ma) h/6
                        let qa = (mb - ma) / (2.0 * h);
                        let qb = ma;
                        let qc = -ma * h / 2.0 + (yb - ya) / h - (mb - ma) * h / 6.0;
                        for b in quadratic_roots(qa, qb, qc) {
                            if b > 0.0 && b < h {
                                let (v, _) = self.eval_piece(k, j, ta + b);
                                consider(ta + b, v);
                            }
                        }
                    }
                }
                best
            })
            .collect()
    }
    /// The sample times: `ε̇` jumps there (linear) or `ε⃛` does (cubic spline); integrators
    /// that stop there keep their full order.
    fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.times[..self.times.len() - 1]
            .iter()
            .map(|t| wrap(self.t0 + t, self.period))
            .collect();
        b.sort_by(f64::total_cmp);
        b
    }
    /// The largest slope of the pieces (linear), or `|Δy/h| + (|M_a| + |M_b|) h/2` (cubic).
    fn rate_bound(&self) -> f64 {
        let m = self.times.len() - 1;
        let mut best: f64 = 0.0;
        for (k, v) in self.values.iter().enumerate() {
            for p in 0..m {
                let h = self.times[p + 1] - self.times[p];
                let mut b = ((v[p + 1] - v[p]) / h).abs();
                if self.interpolation == Interpolation::CubicSpline {
                    b += (self.second[k][p].abs() + self.second[k][p + 1].abs()) * h / 2.0;
                }
                best = best.max(b);
            }
        }
        // rounding of the evaluation
        best * (1.0 + 1e-12)
    }
    /// Piece by piece: a linear difference has its root in closed form; a cubic one is
    /// bracketed with the piece's own bounds (`|d''| ≤ max(|ΔM_a|, |ΔM_b|)`, since `d''` is
    /// linear between the knots' second derivatives, and
    /// `|d'| ≤ |Δslope| + (|ΔM_a| + |ΔM_b|) h/2`). Identical when every sample differs by
    /// no more than the rounding of the data.
    fn crossings(&self, i: usize, j: usize) -> Crossings {
        let m = self.times.len() - 1;
        let (vi, vj) = (&self.values[i], &self.values[j]);
        let size = vi
            .iter()
            .chain(vj.iter())
            .fold(0.0f64, |a, x| a.max(x.abs()));
        let noise = 16.0 * f64::EPSILON * size;
        if vi.iter().zip(vj).all(|(a, b)| (a - b).abs() <= noise) {
            return Crossings::Identical;
        }
        let mut changes = Vec::new();
        let positive = vi[0] - vj[0] >= 0.0;
        let resolution = time_resolution(self.period);
        for p in 0..m {
            let (ta, tb) = (self.times[p], self.times[p + 1]);
            let (da, db) = (vi[p] - vj[p], vi[p + 1] - vj[p + 1]);
            match self.interpolation {
                Interpolation::Linear => {
                    if (da >= 0.0) != (db >= 0.0) {
                        changes.push(Crossing {
                            time: ta + (tb - ta) * (da / (da - db)).clamp(0.0, 1.0),
                            falling: da >= 0.0,
                        });
                    }
                }
                Interpolation::CubicSpline => {
                    let h = tb - ta;
                    let (dma, dmb) = (
                        self.second[i][p] - self.second[j][p],
                        self.second[i][p + 1] - self.second[j][p + 1],
                    );
                    let m2 = dma.abs().max(dmb.abs());
                    let m1 = ((db - da) / h).abs() + (dma.abs() + dmb.abs()) * h / 2.0;
                    let f = |tau: f64| {
                        let (a, ra) = self.eval_piece(i, p, tau);
                        let (b, rb) = self.eval_piece(j, p, tau);
                        (a - b, ra - rb)
                    };
                    certified_sign_changes(
                        &f,
                        (ta, da),
                        (tb, db),
                        (m1, m2),
                        (noise, noise * (1.0 / h + m2 * h)),
                        resolution,
                        &mut changes,
                    );
                }
            }
        }
        for c in &mut changes {
            c.time = wrap(self.t0 + c.time, self.period);
        }
        Crossings::from_changes(changes, positive)
    }
}

/// Real roots of `a x² + b x + c` (numerically stable form); a = 0 handled. The
/// coefficients are first scaled by the power of two that brings the largest into [1, 2), so
/// `b²` and `4ac` cannot overflow (coefficients of 1e154 lost the roots: a fuzz finding); the
/// scaling is exact, so the roots are those of the unscaled formula bit for bit wherever that
/// one did not overflow or underflow.
pub(super) fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 || !scale.is_finite() {
        return Vec::new();
    }
    let k = power_of_two(-(scale.log2().floor() as i32));
    let (a, b, c) = (a * k, b * k, c * k);
    // only an exactly vanishing `a` is linear: a small one still matters where the root is
    // large (`a x²` with |a| = 1e-14 |c| and x ~ 1e7 is 0.3 c; a fuzz finding), and the stable
    // form below gives both roots accurately for any a ≠ 0 (the far one ≈ −b/a, the near one
    // c/q ≈ −c/b)
    if a == 0.0 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

/// `2^e`, exactly, for `e` clamped to the normal exponents [−1022, 1023].
pub(super) fn power_of_two(e: i32) -> f64 {
    f64::from_bits(((e.clamp(-1022, 1023) + 1023) as u64) << 52)
}
