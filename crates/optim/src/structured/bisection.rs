//! The largest eigenvalues of the pencil by bisection on the count (module docs of [`super`],
//! "Bisection"): the starting brackets from counts at the top periodic mode eigenvalues
//! (`initial_counts`), then the top `K` bisected together, two shifts per pass over the modes
//! ([`count_above_two`](StructuredPencil::count_above_two)).

use super::StructuredPencil;
use crate::OptimError;

impl StructuredPencil {
    /// The counts the bisections of the `k` largest eigenvalues start from: `(0, positive)`,
    /// then shifts that bracket the top of the spectrum.
    ///
    /// For the cost `G` the top eigenvalues lie just above the largest periodic mode
    /// eigenvalues `r_(1) > r_(2) > …` (the distinct positive `r_k`): λ₁ is above `r_(1)` by
    /// 5e-12 (relative) at N = 10⁶ and 10⁵, 6e-8 at 10⁴, 5e-6 at 10³ (p = 100, w = 1), where a
    /// bracket `[r_(1), 2r_(1)]` would cost ~50 bisection steps. So the counts are taken at
    /// `r_(k+2)` (by `#{λ > σ} ≥ #{d_k(σ) > 0} − 1` at least `k` eigenvalues lie above it, a
    /// lower bound for all `k`), at `r_(1)`, and at `r_(1)(1 + 2⁻⁴⁰·16ʲ)`, `j = 0, 1, …`, until
    /// nothing lies above (an upper bound within a factor 16 of the distance). Any shift with
    /// its count is a valid bracket end, so these only shorten the bisections. The identity
    /// cost (its own counts, λ₁ far from the u-form's `r_k`) and a pencil without a positive
    /// `r_k` take the former start: an upper bound doubled from `r_(1)`.
    fn initial_counts(&self, k: usize, positive: usize) -> Result<Vec<(f64, usize)>, OptimError> {
        let mut evaluated: Vec<(f64, usize)> = vec![(0.0, positive)];
        // the k + 2 largest distinct positive r_k, descending (k is small: the band)
        let want = k + 2;
        let mut top: Vec<f64> = Vec::with_capacity(want + 1);
        if self.skew.is_none() && want <= 16 {
            for &r in &self.r[1..] {
                let r = r.abs();
                if r > 0.0 && (top.len() < want || r > top[top.len() - 1]) && !top.contains(&r) {
                    let at = top.partition_point(|&t| t > r);
                    top.insert(at, r);
                    top.truncate(want);
                }
            }
        }
        let r1 = top.first().copied().unwrap_or(0.0);
        let overflow = || OptimError::Overflow {
            what: "the eigenvalue bracket",
        };
        if r1 > 0.0 && r1.is_finite() {
            if top.len() == want {
                let lower = top[want - 1];
                let (cl, c1) = self.count_above_two(lower, r1)?;
                evaluated.push((lower, cl));
                evaluated.push((r1, c1));
            } else {
                evaluated.push((r1, self.count_above(r1)?));
            }
            let mut offset = r1 * 2f64.powi(-40);
            for _ in 0..400 {
                let hi = r1 + offset;
                let c = self.count_above(hi)?;
                evaluated.push((hi, c));
                if c == 0 {
                    return Ok(evaluated);
                }
                offset *= 16.0;
            }
            return Err(overflow());
        }
        // the former start: double a periodic estimate until nothing lies above it
        let mut hi = (1..self.dm.len())
            .filter(|&j| self.dm[j] > 0.0)
            .map(|j| (self.dv[j] / self.dm[j]).abs())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        for _ in 0..2000 {
            let c = self.count_above(hi)?;
            evaluated.push((hi, c));
            if c == 0 {
                return Ok(evaluated);
            }
            hi *= 2.0;
        }
        Err(overflow())
    }

    /// The `k` largest eigenvalues, descending, each to machine precision by bisection on
    /// [`count_above`](Self::count_above). Errors if the pencil has fewer than `k` positive
    /// eigenvalues.
    pub fn largest_eigenvalues(&self, k: usize) -> Result<Vec<f64>, OptimError> {
        if k == 0 {
            return Ok(vec![]);
        }
        self.largest_eigenvalues_above_zero(k, self.count_above(0.0)?)
    }

    /// [`largest_eigenvalues`](Self::largest_eigenvalues) given `positive`, the count at 0
    /// (one pass over the modes fewer for a caller that has it).
    pub(crate) fn largest_eigenvalues_above_zero(
        &self,
        k: usize,
        positive: usize,
    ) -> Result<Vec<f64>, OptimError> {
        if k == 0 {
            return Ok(vec![]);
        }
        if positive < k {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "at most the number of positive eigenvalues, ⌊N/2⌋",
            });
        }
        let mut evaluated = self.initial_counts(k, positive)?;
        // all k bisections at once: bracket j from all counts so far, count(lo) ≥ j > count(hi);
        // each round evaluates the midpoints of the open brackets (one count for brackets that
        // coincide, as they do until the eigenvalues separate), two at a time in one pass over
        // the modes, and every count narrows every bracket it falls in. For a separated pair
        // these are the shifts, hence the results, of bisecting one eigenvalue after the other.
        let bracket = |evaluated: &[(f64, usize)], j: usize| {
            let lo = evaluated
                .iter()
                .filter(|(_, c)| *c >= j)
                .map(|(s, _)| *s)
                .fold(f64::NEG_INFINITY, f64::max);
            let hi = evaluated
                .iter()
                .filter(|(_, c)| *c < j)
                .map(|(s, _)| *s)
                .fold(f64::INFINITY, f64::min);
            (lo, hi)
        };
        let mut lo: Vec<f64> = Vec::with_capacity(k);
        let mut hi: Vec<f64> = Vec::with_capacity(k);
        for j in 1..=k {
            let (l, h) = bracket(&evaluated, j);
            lo.push(l);
            hi.push(h);
        }
        let mut done = vec![false; k];
        for _ in 0..1100 {
            let mut mids: Vec<f64> = Vec::with_capacity(k);
            for j in 0..k {
                if done[j] {
                    continue;
                }
                let mid = 0.5 * (lo[j] + hi[j]);
                if !(mid > lo[j] && mid < hi[j]) || hi[j] - lo[j] <= 2.0 * f64::EPSILON * hi[j] {
                    done[j] = true;
                } else if !mids.contains(&mid) {
                    mids.push(mid);
                }
            }
            if mids.is_empty() {
                break;
            }
            let mut counts = Vec::with_capacity(mids.len());
            for m in mids.chunks(2) {
                match *m {
                    [a, b] => {
                        let (ca, cb) = self.count_above_two(a, b)?;
                        counts.push((a, ca));
                        counts.push((b, cb));
                    }
                    [a] => counts.push((a, self.count_above(a)?)),
                    _ => unreachable!("chunks of two"),
                }
            }
            for &(sigma, c) in &counts {
                evaluated.push((sigma, c));
                for j in 0..k {
                    if c > j {
                        if sigma > lo[j] {
                            lo[j] = sigma;
                        }
                    } else if sigma < hi[j] {
                        hi[j] = sigma;
                    }
                }
            }
        }
        Ok((0..k).map(|j| 0.5 * (lo[j] + hi[j])).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::structured::Cost;
    use peristalsis_friction::PModel;

    /// Two counts in one pass are the counts one at a time, at shifts around the top of the
    /// spectrum, on diagonal zeros and far away, for both forms of `c_k`; and the bisection
    /// that uses them gives the eigenvalues of bisecting one after the other (the same bits):
    /// with every kernel the CPU runs (each side the same kernel).
    #[test]
    fn two_counts_in_one_pass_are_two_counts() {
        let cases = [
            (7usize, 1.0),
            (64, 1.0),
            (1001, 1.0),
            (4096, 1.0 / 6.0),
            (30_000, 0.3),
        ];
        for ((n, w), kernel) in cases
            .into_iter()
            .flat_map(|c| Kernel::supported().into_iter().map(move |k| (c, k)))
        {
            let friction = PModel::new(100.0).unwrap();
            let sp =
                StructuredPencil::with_kernel(n, 1.0, friction, Cost::Dissipation { w }, kernel)
                    .unwrap();
            let top = sp.largest_eigenvalues(3.min(n / 2)).unwrap();
            let (v1, m1) = sp.modes(1);
            let mut shifts = vec![0.0, -top[0], 2.0 * top[0], v1 / m1, f64::NAN];
            for t in &top {
                for f in [1.0 - 1e-6, 1.0 - 1e-13, 1.0, 1.0 + 1e-13, 1.0 + 1e-9] {
                    shifts.push(t * f);
                }
            }
            for &a in &shifts {
                for &b in &shifts {
                    let one = (sp.count_above(a), sp.count_above(b));
                    match (one, sp.count_above_two(a, b)) {
                        ((Ok(ca), Ok(cb)), Ok(two)) => {
                            assert_eq!((ca, cb), two, "N = {n}, {a:e}, {b:e}")
                        }
                        ((Err(_), _) | (_, Err(_)), Err(_)) => {}
                        (one, two) => panic!("N = {n}, {a:e}, {b:e}: {one:?} against {two:?}"),
                    }
                }
            }
            // one after the other, as before the bisections ran together: the same start
            // (`initial_counts`), then eigenvalue j from all counts
            let k = top.len();
            let positive = sp.count_above(0.0).unwrap();
            let mut evaluated = sp.initial_counts(k, positive).unwrap();
            for j in 1..=k {
                let mut lo = evaluated
                    .iter()
                    .filter(|e| e.1 >= j)
                    .map(|e| e.0)
                    .fold(f64::NEG_INFINITY, f64::max);
                let mut hi = evaluated
                    .iter()
                    .filter(|e| e.1 < j)
                    .map(|e| e.0)
                    .fold(f64::INFINITY, f64::min);
                loop {
                    let mid = 0.5 * (lo + hi);
                    if !(mid > lo && mid < hi) || hi - lo <= 2.0 * f64::EPSILON * hi {
                        break;
                    }
                    let c = sp.count_above(mid).unwrap();
                    evaluated.push((mid, c));
                    if c >= j { lo = mid } else { hi = mid }
                }
                let one_by_one = 0.5 * (lo + hi);
                assert_eq!(
                    one_by_one.to_bits(),
                    top[j - 1].to_bits(),
                    "N = {n}, λ_{j}: {one_by_one:e} against {:e}",
                    top[j - 1]
                );
            }
        }
    }
}
