//! The structured O(N log N) solver (issue 7) against dense linear algebra: its pieces (mode
//! eigenvalues of the circulants, edge vectors) against the dense u-matrices, its eigenvalue
//! counts against a dense eigensolve at many shifts (including shifts on a diagonal zero), and
//! its top eigenpairs against the dense solver.

use faer::{Mat, Side, c64};
use peristalsis_optim::matrices::{g_matrix, v_matrix};
use peristalsis_optim::periodic::{j_finite, j_periodic};
use peristalsis_optim::structured::ldl_inertia;
use peristalsis_optim::{Cost, StructuredPencil, largest_eigenpair};
use peristalsis_suite::pmodel;
use proptest::prelude::*;

fn cost_matrix(n: usize, l: f64, cost: Cost) -> Mat<f64> {
    match cost {
        Cost::Dissipation { w } => g_matrix(n, l, w).unwrap(),
        Cost::Identity => Mat::identity(n, n),
    }
}

/// All eigenvalues of (iV, M), ascending, by a dense Cholesky reduction to the Hermitian L⁻¹(iV)L⁻ᴴ.
fn dense_eigenvalues(v: &Mat<f64>, m: &Mat<f64>) -> Vec<f64> {
    let n = v.nrows();
    let l = m.llt(Side::Lower).unwrap().L().to_owned();
    // explicit inverse of L by solving L X = I
    let mut x = Mat::<f64>::identity(n, n);
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.as_ref(),
        x.as_mut(),
        faer::Par::Seq,
    );
    let s = &x * v * x.transpose();
    let h = Mat::<c64>::from_fn(n, n, |i, j| c64::new(0.0, 0.5 * (s[(i, j)] - s[(j, i)])));
    h.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

const CASES: [(f64, f64, Cost); 5] = [
    (100.0, 1.0, Cost::Dissipation { w: 1.0 }),
    (0.3, 0.7, Cost::Dissipation { w: 0.0 }),
    (5.0, 1.3, Cost::Dissipation { w: 10.0 }),
    (100.0, 1.0, Cost::Identity),
    (0.0, 2.0, Cost::Dissipation { w: 0.1 }),
];

#[test]
fn pieces_match_the_dense_u_matrices() {
    for n in [2usize, 3, 4, 7, 16, 61, 300] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let v = v_matrix(n, l, pmodel(p)).unwrap();
            let m = cost_matrix(n, l, cost);
            let (j, jp) = (j_finite(n, l), j_periodic(n, l));
            let (vu, mu) = (j.transpose() * &v * &j, j.transpose() * &m * &j);
            let (vs, ms) = (jp.transpose() * &v * &jp, jp.transpose() * &m * &jp);
            // scales of the u-matrices: the largest entries of V and M over L²
            let entry_max = |x: &Mat<f64>| {
                (0..n)
                    .flat_map(|i| (0..n).map(move |j| (i, j)))
                    .map(|(i, j)| x[(i, j)].abs())
                    .fold(0.0, f64::max)
            };
            let scale_v = entry_max(&v) / (l * l);
            let scale_m = entry_max(&m) / (l * l);
            let (dv, dm) = sp.mode_eigenvalues();
            // f_k^H C f_k / N for the dense circulants, all k at once: diag(F^H C F)
            let f = Mat::<c64>::from_fn(n, n, |i, k| {
                c64::from_polar(1.0, std::f64::consts::TAU * ((i * k) % n) as f64 / n as f64)
            });
            let ivs = Mat::<c64>::from_fn(n, n, |i, j| c64::new(0.0, vs[(i, j)]));
            let msc = Mat::<c64>::from_fn(n, n, |i, j| c64::new(ms[(i, j)], 0.0));
            let (cvf, cmf) = (&ivs * &f, &msc * &f);
            let nf = n as f64;
            for k in 0..n {
                let (mut qv, mut qm) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
                for a in 0..n {
                    qv += f[(a, k)].conj() * cvf[(a, k)];
                    qm += f[(a, k)].conj() * cmf[(a, k)];
                }
                assert!(
                    (qv.re / nf - dv[k]).abs() <= 1e-12 * scale_v * nf,
                    "N={n} p={p} k={k}: iv̂ {} vs {}",
                    dv[k],
                    qv.re / nf
                );
                assert!(
                    (qm.re / nf - dm[k]).abs() <= 1e-12 * scale_m * nf,
                    "N={n} k={k}: m̂ {} vs {}",
                    dm[k],
                    qm.re / nf
                );
            }
            let (a, g) = sp.edge_vectors();
            let last = n - 1;
            for i in 0..n {
                // E_V = a e_Nᵀ − e_N aᵀ and E_G = g e_Nᵀ + e_N gᵀ: read them off the last column
                let ev = vu[(i, last)] - vs[(i, last)];
                let eg = mu[(i, last)] - ms[(i, last)];
                if i < last {
                    assert!(
                        (ev - a[i]).abs() <= 1e-12 * scale_v.max(a[i].abs()),
                        "N={n} a[{i}]"
                    );
                    assert!(
                        (eg - g[i]).abs() <= 1e-12 * scale_m.max(g[i].abs()),
                        "N={n} g[{i}]"
                    );
                } else {
                    assert!(ev.abs() <= 1e-12 * scale_v);
                    assert!(
                        (eg - 2.0 * g[i]).abs() <= 1e-12 * scale_m.max(g[i].abs()),
                        "N={n} g[last]"
                    );
                }
                // and nothing else differs
                for jx in 0..last {
                    if i < last {
                        assert!((vu[(i, jx)] - vs[(i, jx)]).abs() <= 1e-12 * scale_v);
                        assert!((mu[(i, jx)] - ms[(i, jx)]).abs() <= 1e-12 * scale_m.max(1e-300));
                    }
                }
            }
            // the O(N) products by V and M against the dense ones
            let x: Vec<c64> = (0..n)
                .map(|i| c64::new((i as f64 * 0.7).sin(), (i as f64 * 0.3).cos()))
                .collect();
            let (vx, mx) = (sp.apply_v(&x), sp.apply_cost(&x));
            let vmax = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| v[(i, j)].abs())
                .fold(0.0, f64::max);
            let mmax = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)].abs())
                .fold(0.0, f64::max);
            for i in 0..n {
                let dvx: c64 = (0..n).map(|jx| x[jx] * v[(i, jx)]).sum();
                let dmx: c64 = (0..n).map(|jx| x[jx] * m[(i, jx)]).sum();
                assert!(
                    (vx[i] - dvx).norm() <= 1e-12 * vmax * n as f64,
                    "N={n} Vx[{i}]"
                );
                assert!(
                    (mx[i] - dmx).norm() <= 1e-12 * mmax * n as f64,
                    "N={n} Mx[{i}]"
                );
            }
            let vf: f64 = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| v[(i, j)].powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((sp.v_frobenius() - vf).abs() <= 1e-12 * vf.max(1e-300));
        }
    }
}

#[test]
fn counts_match_dense_eigenvalues_at_many_shifts() {
    for n in [2usize, 3, 5, 8, 13, 40, 101] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let ev = dense_eigenvalues(
                &v_matrix(n, l, pmodel(p)).unwrap(),
                &cost_matrix(n, l, cost),
            );
            let top = ev[n - 1].abs().max(ev[0].abs());
            let mut shifts: Vec<f64> = ev.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
            shifts.extend([1.5 * top, -1.5 * top, 0.37 * top, -0.61 * top]);
            // shifts on a zero of the diagonal: σ = i v̂_k / m̂_k, a periodic mode eigenvalue
            let (dv, dm) = sp.mode_eigenvalues();
            shifts.extend((1..n).filter(|&k| dm[k] > 0.0).map(|k| dv[k] / dm[k]));
            let mut checked = 0;
            for s in shifts {
                // skip shifts within rounding of an eigenvalue of the pencil
                if ev.iter().any(|&e| (e - s).abs() <= 1e-9 * top) {
                    continue;
                }
                let expected = ev.iter().filter(|&&e| e > s).count();
                assert_eq!(
                    sp.count_above(s).unwrap(),
                    expected,
                    "N={n} p={p} {cost:?} σ={s}"
                );
                checked += 1;
            }
            assert!(checked >= n.saturating_sub(1), "N={n}: {checked} shifts");
        }
    }
}

#[test]
fn top_eigenpairs_match_the_dense_solver() {
    for n in [3usize, 10, 57, 200, 1000] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let s = sp.largest_eigenpair().unwrap();
            let v = v_matrix(n, l, pmodel(p)).unwrap();
            let m = cost_matrix(n, l, cost);
            let d = largest_eigenpair(&v, &m, "M").unwrap();
            let rel = (s.lambda - d.lambda).abs() / d.lambda;
            assert!(
                rel <= 1e-12,
                "N={n} p={p} {cost:?}: λ {} vs {} ({rel:.1e})",
                s.lambda,
                d.lambda
            );
            // λ₂ from the full dense spectrum (the SᵀS route of the dense solver loses half the
            // digits of a zero eigenvalue)
            if n <= 200 {
                let ev = dense_eigenvalues(&v, &m);
                assert!(
                    (s.second - ev[n - 2]).abs() <= 1e-11 * d.lambda,
                    "N={n}: λ₂ {} vs {}",
                    s.second,
                    ev[n - 2]
                );
            } else {
                assert!(
                    (s.second - d.second).abs() <= 1e-10 * d.lambda,
                    "N={n}: λ₂ {} vs {}",
                    s.second,
                    d.second
                );
            }
            assert!(
                s.residual <= 1e-10,
                "N={n} p={p} {cost:?}: residual {:.1e}",
                s.residual
            );
            // both eigenvectors are M-normalised; they agree up to a phase within the bound the
            // gap allows: 1 − |e_s^H M e_d| ≤ (‖r‖/(gap·λ))² with r the M⁻¹-norm residual
            let md: Vec<c64> = (0..n)
                .map(|i| (0..n).map(|j| d.vector[j] * m[(i, j)]).sum())
                .collect();
            let overlap: c64 = s.vector.iter().zip(&md).map(|(a, b)| a.conj() * b).sum();
            let gap = d.lambda - d.second;
            assert!(
                (1.0 - overlap.norm()).abs()
                    <= 1e-6_f64.max(1e3 * (s.residual * sp.v_frobenius() / gap).powi(2)),
                "N={n} p={p} {cost:?}: |overlap| = {} (gap {gap:.2e})",
                overlap.norm()
            );
        }
    }
}

/// The fused pass of `refine` (strains, normalisation and residual together) gives the vector of
/// `eigenvector` (which uses the same pass, so this part guards the call sites) and the residual
/// of the separate `residual` sweep: at the eigenvalue (both at rounding level) and
/// at a shift off it by 1e-6 relative, where the residual (~1e-7 of `‖V‖‖e‖`) is the shift's
/// error and both must agree to 1e-4 relative (the two evaluations round differently, and `Ve`,
/// `λMe` cancel to the residual; a wrong term would be off by O(1) of it).
#[test]
fn the_fused_residual_is_the_residual_of_the_eigenvector() {
    for n in [3usize, 10, 57, 1000, 2000, 20_000] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let top = sp.largest_eigenvalues(1).unwrap()[0];
            for shift in [top, top * (1.0 + 1e-6)] {
                let z = sp.fourier_eigenvector(shift).unwrap();
                // at the eigenvalue: the Rayleigh quotient (what `refine` does)
                let lambda = if shift == top {
                    sp.fourier_rayleigh_quotient(&z)
                } else {
                    shift
                };
                let (e, r) = sp.strains_and_residual(z, lambda).unwrap();
                // `eigenvector` takes this pass for the cost G; for the identity cost it takes
                // the skew-circulant form (`identity_cost_eigenpairs_stay_at_rounding`)
                if !matches!(cost, Cost::Identity) {
                    let want = sp.eigenvector(shift).unwrap();
                    let diff: f64 = e.iter().zip(&want).map(|(a, b)| (a - b).norm_sqr()).sum();
                    let size: f64 = want.iter().map(|b| b.norm_sqr()).sum();
                    assert!(
                        diff.sqrt() <= 1e-13 * size.sqrt(),
                        "N={n} p={p} {cost:?}: vectors differ by {:.1e}",
                        (diff / size).sqrt()
                    );
                }
                let r_want = sp.residual(lambda, &e);
                // (with the identity cost the u-form's residual grows like N²ε: 4e-11 at
                // N = 1000, 5e-10 at 2000; module docs of `structured`, "Accuracy of the
                // eigenvector", which is why the solver does not use it there)
                let bounded = n <= 1000 || !matches!(cost, Cost::Identity);
                if shift == top && n <= 2000 && bounded {
                    assert!(
                        r <= 1e-10 && r_want <= 1e-10,
                        "N={n} p={p} {cost:?}: {r:e} {r_want:e}"
                    );
                }
                if shift != top {
                    assert!(
                        r > 1e-9,
                        "N={n} p={p} {cost:?}: residual {r:e} off the eigenvalue"
                    );
                }
                // rounding-level residuals (~1e-15, growing with N through the prefix sums,
                // which the fused sweep adds in eight ranges and `residual` in one) may differ
                // by any factor; larger ones agree
                let floor = 1e-14 * (n as f64 / 1000.0).max(1.0);
                assert!(
                    (r - r_want).abs() <= 1e-4 * r_want + floor,
                    "N={n} p={p} {cost:?}: residual {r:e} against {r_want:e}"
                );
            }
        }
    }
}

/// The identity cost (`M = I`) by the skew-circulant form of `iV` (`structured::skew`): the
/// top eigenvalues against the dense solver, every residual of the band at rounding up to
/// N = 10⁶ (the u-form gave 1.5e-9 at 2·10⁴ and an inconsistent eigenpair at 10⁵), and the
/// top eigenvalue against its continuum limit `(p − 1)L/(2u*)`, `tan u* = −u*/3`, computed
/// here by bisection: the relative distance to it falls like `C/N²` with one `C` at
/// N = 2000 and 20 000 (a wrong count or eigenvalue at either N would change `C`).
#[test]
fn identity_cost_eigenpairs_stay_at_rounding() {
    // u* in (π/2, π): tan u + u/3 increases from −∞ to π/3 there
    let (mut lo, mut hi) = (std::f64::consts::FRAC_PI_2 + 1e-9, std::f64::consts::PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid.tan() + mid / 3.0 < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let u = 0.5 * (lo + hi);
    let mut coefficients = Vec::new();
    for (n, p, l) in [
        (7usize, 100.0, 1.0),
        (40, 0.3, 0.7),
        (333, 5.0, 1.3),
        (2000, 100.0, 1.0),
        (20_000, 100.0, 1.0),
        (1_000_000, 100.0, 1.0),
    ] {
        let sp = StructuredPencil::new(n, l, pmodel(p), Cost::Identity).unwrap();
        let top = sp.largest_eigenpair().unwrap();
        let bound = 1e-15 * (n as f64).sqrt().max(10.0);
        assert!(
            top.residual <= bound,
            "N={n} p={p}: residual {:.1e}",
            top.residual
        );
        // the returned vector is normalised, and the separate residual sweep is at rounding too
        let norm: f64 = top.vector.iter().map(|z| z.norm_sqr()).sum();
        assert!((norm - 1.0).abs() <= 1e-12, "N={n}: e^H e = {norm}");
        let r = sp.residual(top.lambda, &top.vector);
        assert!(r <= bound, "N={n}: residual sweep {r:e}");
        for lambda in sp.largest_eigenvalues(3.min(n / 2)).unwrap() {
            let (_, _, residual) = sp.refine(lambda).unwrap();
            assert!(
                residual <= bound,
                "N={n} λ={lambda}: residual {residual:.1e}"
            );
        }
        if n <= 2000 {
            let v = v_matrix(n, l, pmodel(p)).unwrap();
            let d = largest_eigenpair(&v, &Mat::identity(n, n), "I").unwrap();
            let rel = (top.lambda - d.lambda).abs() / d.lambda;
            assert!(
                rel <= 1e-13,
                "N={n} p={p}: λ {} vs {}",
                top.lambda,
                d.lambda
            );
        }
        if p == 100.0 && n >= 2000 {
            let limit = (p - 1.0) * l / (2.0 * u);
            coefficients.push((n, (limit - top.lambda) / limit * (n * n) as f64));
        }
    }
    let (c0, c1) = (coefficients[0].1, coefficients[1].1);
    assert!(
        c0 > 0.0 && (c1 - c0).abs() <= 1e-5 * c0,
        "C(N): {coefficients:?}"
    );
    // at N = 10⁶ the distance (1.7e-12) is near rounding: C within 1e-3
    let c2 = coefficients[2].1;
    assert!((c2 - c0).abs() <= 1e-3 * c0, "C(N): {coefficients:?}");
}

/// The optimal gait of every (A, B) combination is the same with either solver: eigenvalue,
/// harmonic, moduli and phases, predicted displacement.
#[test]
fn structured_gaits_match_dense_gaits_for_every_cost() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    let kinds = [
        CostMatrix::Zero,
        CostMatrix::Identity,
        CostMatrix::Dissipation,
    ];
    for n in [4usize, 15, 64] {
        for a in kinds {
            for b in kinds {
                if a == CostMatrix::Zero && b == CostMatrix::Zero {
                    continue;
                }
                let problem = GaitProblem {
                    segments: n,
                    length: 0.9,
                    friction: pmodel(100.0),
                    w: 1.0,
                    period: 0.8,
                    cost: 0.01,
                    a,
                    b,
                };
                let d = problem.solve_with(Solver::Dense).unwrap();
                let s = problem.solve_with(Solver::Structured).unwrap();
                let tag = format!("N={n} a={a:?} b={b:?}");
                assert_eq!(d.harmonic, s.harmonic, "{tag}");
                assert!(
                    (d.eigen.lambda - s.eigen.lambda).abs() <= 1e-12 * d.eigen.lambda,
                    "{tag}: {} vs {}",
                    d.eigen.lambda,
                    s.eigen.lambda
                );
                assert!(
                    (d.predicted_displacement - s.predicted_displacement).abs()
                        <= 1e-12 * d.predicted_displacement,
                    "{tag}"
                );
                for i in 0..n {
                    assert!(
                        (d.moduli[i] - s.moduli[i]).abs() <= 1e-8 * d.moduli[0],
                        "{tag}: ρ_{i}"
                    );
                    let dphi = peristalsis_optim::wrap_angle(d.phases[i] - s.phases[i]);
                    assert!(
                        dphi.abs() <= 1e-8,
                        "{tag}: ϑ_{i} {} vs {}",
                        d.phases[i],
                        s.phases[i]
                    );
                }
            }
        }
    }
}

/// The near-optimal band: the K best eigenvalues and the one after them agree between the
/// solvers, each gait has cost c, and the best one is the optimal gait.
#[test]
fn the_band_of_near_optimal_gaits_agrees_between_solvers() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    for (n, b) in [
        (40usize, CostMatrix::Dissipation),
        (31, CostMatrix::Identity),
    ] {
        let problem = GaitProblem {
            segments: n,
            length: 1.0,
            friction: pmodel(100.0),
            w: 1.0,
            period: 1.0,
            cost: 1.0,
            a: CostMatrix::Zero,
            b,
        };
        let k = 5;
        let d = problem.band(k, Solver::Dense).unwrap();
        let s = problem.band(k, Solver::Structured).unwrap();
        let opt = problem.solve().unwrap();
        assert_eq!(d.gaits.len(), k);
        assert!((d.gaits[0].eigen.lambda - opt.eigen.lambda).abs() <= 1e-12 * opt.eigen.lambda);
        for j in 0..k {
            let (x, y) = (d.gaits[j].eigen.lambda, s.gaits[j].eigen.lambda);
            assert!(
                (x - y).abs() <= 1e-11 * opt.eigen.lambda,
                "N={n} j={j}: {x} vs {y}"
            );
            assert!(s.gaits[j].eigen.residual <= 1e-10 && d.gaits[j].eigen.residual <= 1e-10);
            if j > 0 {
                assert!(x < d.gaits[j - 1].eigen.lambda);
            }
        }
        assert!(
            (d.next - s.next).abs() <= 1e-11 * opt.eigen.lambda,
            "{} vs {}",
            d.next,
            s.next
        );
        assert!(d.next < d.gaits[k - 1].eigen.lambda);
        // the moduli of the best band gait are those of the optimal gait
        for i in 0..n {
            assert!((s.gaits[0].moduli[i] - opt.moduli[i]).abs() <= 1e-8 * opt.moduli[0]);
        }
    }
}

/// A unitary m×m matrix by modified Gram–Schmidt on the columns `re + i im` (`None` if they are
/// nearly dependent).
fn unitary(m: usize, re: &[f64], im: &[f64]) -> Option<Mat<c64>> {
    let mut u = Mat::<c64>::from_fn(m, m, |i, j| c64::new(re[i * m + j], im[i * m + j]));
    for j in 0..m {
        for k in 0..j {
            let d: c64 = (0..m).map(|i| u[(i, k)].conj() * u[(i, j)]).sum();
            for i in 0..m {
                let x = u[(i, k)] * d;
                u[(i, j)] -= x;
            }
        }
        let norm = (0..m).map(|i| u[(i, j)].norm_sqr()).sum::<f64>().sqrt();
        if !(norm > 1e-3) {
            return None;
        }
        for i in 0..m {
            u[(i, j)] /= norm;
        }
    }
    Some(u)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// The identity cost (skew-circulant form) at random N, p, L: the count at random shifts
    /// (and at the shifts on the top eigenvalues' midpoints) equals the dense count, and the top
    /// eigenpair has the dense eigenvalue and a residual at rounding.
    #[test]
    fn identity_counts_and_eigenpairs_match_dense(
        n in 2usize..90,
        p in prop_oneof![0.0f64..0.95, 1.05f64..300.0],
        log_l in -2.0f64..2.0,
        fractions in prop::collection::vec(-1.3f64..1.3, 12),
    ) {
        let l = 10f64.powf(log_l);
        let sp = StructuredPencil::new(n, l, pmodel(p), Cost::Identity).unwrap();
        let v = v_matrix(n, l, pmodel(p)).unwrap();
        let ev = dense_eigenvalues(&v, &Mat::identity(n, n));
        let top = ev[n - 1].abs().max(ev[0].abs());
        let mut shifts: Vec<f64> = fractions.iter().map(|f| f * top).collect();
        shifts.extend(ev.windows(2).rev().take(4).map(|w| 0.5 * (w[0] + w[1])));
        for s in shifts {
            if ev.iter().any(|&e| (e - s).abs() <= 1e-9 * top) {
                continue;
            }
            let expected = ev.iter().filter(|&&e| e > s).count();
            prop_assert_eq!(sp.count_above(s).unwrap(), expected, "N={} p={} L={} σ={}", n, p, l, s);
        }
        let pair = sp.largest_eigenpair();
        // a degenerate top pair (the dense spectrum tells) is reported, not hidden
        if ev.len() >= 2 && (ev[n - 1] - ev[n - 2]) / ev[n - 1] <= 1e-12 {
            prop_assert!(pair.is_err());
        } else {
            let pair = pair.unwrap();
            prop_assert!((pair.lambda - ev[n - 1]).abs() <= 1e-12 * top, "λ {} vs {}", pair.lambda, ev[n - 1]);
            prop_assert!(pair.residual <= 1e-14, "residual {:e}", pair.residual);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// The LDL^H inertia of the count's capacitance matrices (`ldl_inertia`) on random Hermitian
    /// 3×3 and 4×4 matrices `U diag(μ) U^H`: well-conditioned, near-singular (smallest |μ| down
    /// to 1e-18, or 0) and graded by powers of two over ±2²⁰ on both sides (a congruence: the
    /// inertia is unchanged, as with the strongly graded capacitance matrices at large N). When
    /// it answers it agrees with the construction and with the eigensolver; it must refuse a
    /// matrix singular to working precision.
    #[test]
    fn ldl_inertia_agrees_with_the_eigensolver(
        m in 3usize..=4,
        re in prop::collection::vec(-1.0f64..1.0, 16),
        im in prop::collection::vec(-1.0f64..1.0, 16),
        positive in prop::collection::vec(any::<bool>(), 4),
        log_mu in prop::collection::vec(-3.0f64..0.0, 4),
        tiny in prop_oneof![
            Just(None),
            (-18.0f64..-6.0).prop_map(Some),
            Just(Some(f64::NEG_INFINITY)),
        ],
        grade in prop::collection::vec(-20i32..=20, 4),
        graded in any::<bool>(),
    ) {
        let u = unitary(m, &re, &im);
        prop_assume!(u.is_some());
        let u = u.unwrap();
        let mut mu: Vec<f64> = (0..m)
            .map(|i| if positive[i] { 1.0 } else { -1.0 } * 10f64.powf(log_mu[i]))
            .collect();
        if let Some(t) = tiny {
            mu[0] = mu[0].signum() * 10f64.powf(t);
        }
        let h = Mat::<c64>::from_fn(m, m, |i, j| {
            (0..m).map(|k| u[(i, k)] * mu[k] * u[(j, k)].conj()).sum()
        });
        let h = Mat::<c64>::from_fn(m, m, |i, j| if i == j { c64::new(h[(i, i)].re, 0.0) } else { h[(i, j)] });
        let expected = (mu.iter().filter(|&&x| x > 0.0).count(), mu.iter().filter(|&&x| x < 0.0).count());
        // the smallest |μ| relative to the largest
        let smallest = mu.iter().fold(f64::INFINITY, |a, &x| a.min(x.abs()))
            / mu.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        // the ungraded matrix: against the eigensolver
        let ev = h.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let norm = ev.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        match ldl_inertia(h.as_ref()) {
            Some((p, q)) => {
                prop_assert_eq!(p + q, m);
                if ev.iter().all(|x| x.abs() > 1e-14 * norm) {
                    prop_assert_eq!(p, ev.iter().filter(|&&x| x > 0.0).count());
                }
                if smallest >= 1e-12 {
                    prop_assert_eq!((p, q), expected);
                }
                // it answers only where the signs are certain
                prop_assert!(smallest > 1e-15, "answered for a singular matrix: μ = {mu:?}");
            }
            None => prop_assert!(smallest < 1e-9, "refused a matrix with μ = {mu:?}"),
        }
        // graded: D h D with D = diag(2^g) is exact, so its inertia is that of h
        if graded {
            let d: Vec<f64> = grade.iter().map(|&g| 2f64.powi(g)).collect();
            let a = Mat::<c64>::from_fn(m, m, |i, j| h[(i, j)] * (d[i] * d[j]));
            // (equilibration does not undo every grading: it may refuse where the ungraded
            // matrix is fine, and the count then asks the eigensolver)
            if let Some((p, q)) = ldl_inertia(a.as_ref()) {
                prop_assert_eq!(p + q, m);
                if smallest >= 1e-12 {
                    prop_assert_eq!((p, q), expected);
                }
            }
        }
    }
}

/// Shifts within ~1e-12 (relative) of a periodic mode eigenvalue: at N = 20000 (p = 100,
/// L = 1, w = 1) λ₁ lies 4.9e-12 above the largest mode eigenvalue `r_(1)`, a count between
/// them is wrong (`det S` of the count loses ~12 digits to the dominant mode), and the first
/// Rayleigh quotient's eigenvector had residual 3.8e-10 and λ 4.9e-12 low. The refinement's
/// further steps restore both. Checked independently of the counts: the residual by the O(N)
/// ε-space products, the ε-space Rayleigh quotient, and λ₁·N, which is the same to ~1e-14
/// at N = 20000, 40000 and 80000 (the continuum limit of issue 7 at fixed L/N spacing).
#[test]
fn near_pole_eigenpairs_are_refined() {
    let mut scaled = Vec::new();
    for n in [20_000usize, 40_000, 80_000] {
        let sp =
            StructuredPencil::new(n, 1.0, pmodel(100.0), Cost::Dissipation { w: 1.0 }).unwrap();
        let top = sp.largest_eigenpair().unwrap();
        let r = sp.residual(top.lambda, &top.vector);
        assert!(
            top.residual <= 1e-13 && r <= 1e-13,
            "N = {n}: residuals {:e}, {r:e}",
            top.residual
        );
        let (ve, me) = (sp.apply_v(&top.vector), sp.apply_cost(&top.vector));
        let num: f64 = top
            .vector
            .iter()
            .zip(&ve)
            .map(|(e, v)| (e.conj() * c64::new(0.0, 1.0) * v).re)
            .sum();
        let den: f64 = top
            .vector
            .iter()
            .zip(&me)
            .map(|(e, m)| (e.conj() * m).re)
            .sum();
        assert!(
            (num / den - top.lambda).abs() <= 1e-12 * top.lambda,
            "N = {n}: {} against {}",
            num / den,
            top.lambda
        );
        scaled.push(top.lambda * n as f64);
        let bisected = sp.largest_eigenvalues(1).unwrap()[0];
        eprintln!(
            "N = {n}: λ = {:.17e}, bisected {:.3e} away, λN = {:.17e}",
            top.lambda,
            (bisected - top.lambda) / top.lambda,
            top.lambda * n as f64
        );
    }
    for s in &scaled {
        assert!(
            (s - scaled[1]).abs() <= 1e-12 * scaled[1],
            "λ₁N: {scaled:?}"
        );
    }
}

/// Gaits at lengths far from 1 (both solvers work at L = 1 with `w/L³` and rescale,
/// `GaitProblem::unit_pencil`), checked with the pencil at the given L: the residual by its
/// O(N) ε-space products, `e^H G e = 1` by its product, and the structured λ against the
/// dense one (N ≤ 1001), whose own residual is checked the same way. Before: at N = 20000,
/// L = 10³, w = 10⁹ the pencil solved at that length gave residual 1.0e-10 (and λ 4.5e-13
/// away); at N = 1001, L = 10⁴ the dense solver on the matrices at that length gave λ 2e-5 off
/// (residual 2.3e-7), and at L = 100 a spurious degeneracy.
#[test]
fn structured_gaits_are_invariant_under_length_scaling() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    let mut dense_compared = 0;
    for (n, l, p, w) in [
        (30usize, 1e4, 100.0, 1e6),
        (30, 1e-4, 100.0, 1.0),
        (1001, 1e2, 0.5, 0.0),
        (1001, 1e4, 0.5, 0.0),
        (1001, 1e-2, 100.0, 1.0),
        (20_000, 1e3, 100.0, 1e9),
    ] {
        let problem = GaitProblem {
            segments: n,
            length: l,
            friction: pmodel(p),
            w,
            period: 1.0,
            cost: 1.0,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        };
        let g = problem.solve_with(Solver::Structured).unwrap();
        let sp = StructuredPencil::new(n, l, pmodel(p), Cost::Dissipation { w }).unwrap();
        let r = sp.residual(g.eigen.lambda, &g.eigen.vector);
        assert!(
            r <= 1e-11 && g.eigen.residual <= 1e-11,
            "N = {n}, L = {l}: residual {r:e}"
        );
        // B = G at T = 1: the gait's eigenvector has e^H G e = 1
        let me = sp.apply_cost(&g.eigen.vector);
        let cost: f64 = g
            .eigen
            .vector
            .iter()
            .zip(&me)
            .map(|(a, b)| (a.conj() * b).re)
            .sum();
        assert!(
            (cost - 1.0).abs() <= 1e-12,
            "N = {n}, L = {l}: e^H G e = {cost}"
        );
        if n <= 1001 {
            let d = problem.solve_with(Solver::Dense).unwrap();
            dense_compared += 1;
            let rel = (d.eigen.lambda - g.eigen.lambda).abs() / d.eigen.lambda;
            assert!(
                rel <= 1e-12,
                "N = {n}, L = {l}: λ {} against dense {}",
                g.eigen.lambda,
                d.eigen.lambda
            );
            let rd = sp.residual(d.eigen.lambda, &d.eigen.vector);
            assert!(rd <= 1e-13, "N = {n}, L = {l}: dense residual {rd:e}");
        }
    }
    assert!(
        dense_compared == 5,
        "{dense_compared} cases compared with the dense solver"
    );
}
