//! The eigenpair at a bisected eigenvalue ([`StructuredPencil::refine`]): the eigenvector there,
//! the eigenvalue refined as its Rayleigh quotient, further quotient steps next to a mode
//! eigenvalue, and the strains `e = J F z` (eq. 15) normalised `e^H M e = 1` (`M = G` of
//! eq. 31, or `I`) by the quotient's denominator or by the residual's sweep (module docs of
//! [`super`], "Eigenpairs").

use super::StructuredPencil;
use super::fourier::scaled_strains;
use crate::OptimError;
use faer::c64;

/// The residual above which [`StructuredPencil::refine`] takes more steps: rounding leaves
/// 2e-15..8e-14 for N up to 10⁶ (p = 100, w = 1).
const REFINE_RESIDUAL: f64 = 1e-12;

/// At most this many more steps of [`StructuredPencil::refine`].
const REFINE_STEPS: usize = 3;

impl StructuredPencil {
    /// The eigenvector at a bisected eigenvalue and the eigenvalue refined as its Rayleigh
    /// quotient (error quadratic in the eigenvector's, evaluated in Fourier coordinates). A
    /// refinement that moves the eigenvalue by more than 1e-8 relative means the count and the
    /// eigenvector disagree, and is reported.
    ///
    /// Returns the quotient, the eigenvector (`e^H M e = 1`) and its residual
    /// ([`residual`](Self::residual) at the quotient), the last two from the same two passes
    /// over the strains ([`strains_and_residual`](Self::strains_and_residual)).
    ///
    /// With the identity cost the eigenvector is the closed form of [`skew`](super::skew) at
    /// `lambda` and the quotient its own, in the twisted Fourier coordinates.
    ///
    /// For the cost `G`, a residual above `REFINE_RESIDUAL` (1e-12) takes up to
    /// `REFINE_STEPS` (3) more steps, each the eigenvector at the previous quotient (a Rayleigh
    /// quotient iteration on the secular form), keeping the best residual. This is for shifts
    /// within ~1e-12 (relative) of a mode eigenvalue `r_k`: at N = 20000 (p = 100, L = 1,
    /// w = 1) λ₁ lies 4.9e-12 above `r_(1)`, the count at `r_(1)(1 + 2⁻⁴⁰)`, between the two,
    /// is 0 (wrong; the likely cause: the sums of `S` are dominated by that one mode, whose
    /// leading parts cancel in `det S`), the bisection stops 4e-12 below λ₁ and the first
    /// quotient's eigenvector has residual 3.8e-10; two more steps give 4.5e-14 and λ₁ to
    /// rounding (suite test `near_pole_eigenpairs_are_refined`). The counts themselves, hence
    /// `second` and the band's bisected eigenvalues, are not corrected there.
    pub fn refine(&self, lambda: f64) -> Result<(f64, Vec<c64>, f64), OptimError> {
        let check = |rq: f64| {
            if (rq - lambda).abs() <= 1e-8 * lambda.abs() {
                Ok(())
            } else {
                Err(OptimError::EigenSolver(format!(
                    "structured solver: bisection gives λ = {lambda}, the Rayleigh quotient of its eigenvector {rq}"
                )))
            }
        };
        if let Some(sk) = &self.skew {
            let rq = sk.rayleigh_quotient(lambda);
            check(rq)?;
            let (e, residual) = self.normalised_with_residual(sk.eigenvector(lambda)?, rq)?;
            return Ok((rq, e, residual));
        }
        let step = |lambda: f64| -> Result<(f64, Vec<c64>, f64), OptimError> {
            let (z, (num, den)) = self.fourier_eigenvector_quotient(lambda)?;
            let rq = num / den;
            let (e, residual) = self.strains_with_residual(z, rq, den)?;
            Ok((rq, e, residual))
        };
        let mut best = step(lambda)?;
        check(best.0)?;
        for _ in 0..REFINE_STEPS {
            if !(best.2 > REFINE_RESIDUAL) {
                break;
            }
            let next = step(best.0)?;
            if !(next.2 < best.2) {
                break;
            }
            best = next;
        }
        Ok(best)
    }

    /// [`strains_and_residual`](Self::strains_and_residual) normalised by `den = z^H F^H M_u F z`
    /// (the quotient's denominator, `= e^H M e` for `e = J F z`): the inverse FFT gives
    /// `√N F z`, so `e = J F z` is `(u_j − u_{j−1})/(L√N)` of its output `u`, and the
    /// normalised strains are those differences times `1/(L√(N den))`, one pass over the strains
    /// fewer than normalising after the residual's sweep. That sweep's `e^H M e` must then be 1;
    /// a departure beyond 1e-6 (rounding leaves ~1e-11 at N = 10⁶) means the Fourier and the
    /// strain forms disagree, and is reported.
    fn strains_with_residual(
        &self,
        mut e: Vec<c64>,
        lambda: f64,
        den: f64,
    ) -> Result<(Vec<c64>, f64), OptimError> {
        let scale = 1.0 / (self.length * (self.n as f64 * den).sqrt());
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(OptimError::EigenSolver(format!(
                "the structured eigenvector has e^H M e = {den:e} in Fourier coordinates"
            )));
        }
        scaled_strains(&mut e, scale, self.dispatch);
        let (norm, r2, en2) = self.residual_sums(&e, lambda);
        if !((norm - 1.0).abs() <= 1e-6) {
            return Err(OptimError::EigenSolver(format!(
                "the structured eigenvector has e^H M e = {norm:e} after its normalisation by the Fourier form"
            )));
        }
        Ok((e, self.relative_residual(r2, en2)))
    }

    /// The strains `e = J F z` of the Fourier eigenvector `z`, normalised `e^H M e = 1`, and
    /// their [`residual`](Self::residual) at `lambda`, in two passes after the inverse FFT: the differences `e_i ∝ u_i − u_{i−1}` with
    /// the totals the products by `V` and `M` start from, then one sweep of both products that
    /// sums `e^H M e`, `‖iVe − λMe‖²` and `‖e‖²`. The residual is a ratio, the same for `e` and
    /// any multiple of it, so it is taken before the normalisation.
    pub fn strains_and_residual(
        &self,
        mut e: Vec<c64>,
        lambda: f64,
    ) -> Result<(Vec<c64>, f64), OptimError> {
        // L e = J (√N u) up to the factor (a product by 1 is exact)
        scaled_strains(&mut e, 1.0, self.dispatch);
        self.normalised_with_residual(e, lambda)
    }

    /// `e` normalised `e^H M e = 1` and its [`residual`](Self::residual) at `lambda`, from one
    /// sweep of both products ([`residual_sums`](Self::residual_sums)).
    pub(super) fn normalised_with_residual(
        &self,
        mut e: Vec<c64>,
        lambda: f64,
    ) -> Result<(Vec<c64>, f64), OptimError> {
        let (norm, r2, en2) = self.residual_sums(&e, lambda);
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(OptimError::EigenSolver(
                "the structured eigenvector vanished".into(),
            ));
        }
        let scale = 1.0 / norm.sqrt();
        for v in &mut e {
            *v *= scale;
        }
        Ok((e, self.relative_residual(r2, en2)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structured::Cost;
    use peristalsis_friction::PModel;

    /// The strains normalised by the Fourier form of `e^H M e` (what `refine` returns) against
    /// the strains normalised after the fact in ε-coordinates (`strains_and_residual`), and
    /// `e^H M e = 1` by the O(N) product `apply_cost`: a wrong factor `L√N` would fail both.
    #[test]
    fn fourier_normalisation_gives_unit_cost() {
        for (n, l, w) in [
            (30usize, 1.0, 1.0),
            (257, 0.3, 0.0),
            (1000, 2.0, 10.0),
            (30_000, 1.0, 1.0),
        ] {
            let sp =
                StructuredPencil::new(n, l, PModel::new(100.0).unwrap(), Cost::Dissipation { w })
                    .unwrap();
            let top = sp.largest_eigenvalues(1).unwrap()[0];
            let (rq, e, residual) = sp.refine(top).unwrap();
            let (z, _) = sp.fourier_eigenvector_quotient(top).unwrap();
            let (f, r2) = sp.strains_and_residual(z, rq).unwrap();
            let me = sp.apply_cost(&e);
            // a sum of N prefix-sum products: c·√N·ε (probabilistic bound), c = 26 at N = 30000
            let cost: f64 = e.iter().zip(&me).map(|(a, b)| (a.conj() * b).re).sum();
            assert!((cost - 1.0).abs() <= 1e-12, "N = {n}: e^H M e = {cost}");
            let diff = e
                .iter()
                .zip(&f)
                .map(|(a, b)| (a - b).norm_sqr())
                .sum::<f64>()
                .sqrt();
            let size = f.iter().map(|b| b.norm_sqr()).sum::<f64>().sqrt();
            // two normalisations of one vector (one kernel): their scale factors differ by the
            // rounding of e^H M e, as above
            assert!(diff <= 1e-12 * size, "N = {n}: {diff:e} against {size:e}");
            // both within the solver's requirement 1e-10 (a residual is a ratio, blind to the
            // normalisation; the suite bounds it tighter where that is the point)
            assert!(residual.max(r2) <= 1e-10, "N = {n}: {residual:e} {r2:e}");
        }
    }
}
