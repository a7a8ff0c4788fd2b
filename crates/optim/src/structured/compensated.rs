//! Compensated (TwoSum) summation: one running sum ([`Compensated`]) and `LANES` independent
//! ones ([`CompensatedLanes`], [`add_lanes`]). The Rayleigh quotient in Fourier coordinates
//! takes its sums this way (with the identity cost the two parts of its denominator cancel;
//! module docs of [`super`], "Eigenpairs"), and so does [`super::skew`].

use super::count_kernel::LANES;

/// A sum with a running compensation of its rounding errors (TwoSum; error ~ε|sum| + Nε²Σ|x|
/// instead of ~Nε Σ|x|).
#[derive(Clone, Copy, Default)]
pub(super) struct Compensated {
    sum: f64,
    error: f64,
}

impl Compensated {
    pub(super) fn add(&mut self, x: f64) {
        let t = self.sum + x;
        let z = t - self.sum;
        self.error += (self.sum - (t - z)) + (x - z);
        self.sum = t;
    }

    pub(super) fn value(&self) -> f64 {
        self.sum + self.error
    }
}

/// `LANES` independent compensated sums (one chain of additions per lane).
#[derive(Clone, Copy, Default)]
pub(super) struct CompensatedLanes {
    sum: [f64; LANES],
    error: [f64; LANES],
}

impl CompensatedLanes {
    #[inline(always)]
    pub(super) fn add(&mut self, l: usize, x: f64) {
        let s = self.sum[l];
        let t = s + x;
        let z = t - s;
        self.error[l] += (s - (t - z)) + (x - z);
        self.sum[l] = t;
    }

    pub(super) fn value(&self) -> f64 {
        let mut c = Compensated::default();
        for l in 0..LANES {
            c.add(self.sum[l]);
        }
        c.value() + self.error.iter().sum::<f64>()
    }
}

/// Adds the six terms `t` to lane `l` of the six sums of the Rayleigh quotient.
#[inline(always)]
pub(super) fn add_lanes(acc: &mut [CompensatedLanes; 6], l: usize, t: [f64; 6]) {
    for (a, x) in acc.iter_mut().zip(t) {
        a.add(l, x);
    }
}
