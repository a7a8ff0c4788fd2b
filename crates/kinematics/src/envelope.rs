//! The most contracted segments over a period: where the strains of two segments cross, and
//! the lower envelope `S(t) = argmin_n ε_n(t)` of a history as a finite list of intervals.
//!
//! This is the kinematic half of the `p = ∞` (free-slip / perfect-grip) crawler: there the
//! friction weights of eq. (11) are the indicator of `S(t)` (shared equally inside `S`), so the
//! motion is fixed by *when* the lowest segment changes. Those times are the sign changes of
//! the differences `ε_i − ε_j`, which every history computes from its own form
//! ([`StrainHistory::crossings`]):
//!
//! - harmonics `m + a sin(ωt + φ)`: `ε_i − ε_j = Δm + C sin(ωt + ψ)`, two roots in closed form;
//! - Fourier series and cubic-spline tables: a certified bracketing ([`certified_sign_changes`])
//!   that proves each sub-interval root-free (`|d(a)| + |d(b)| > M₁ (b − a)` with `M₁ ≥ |d'|`)
//!   or monotone (`|d'(mid)| > M₂ (b − a)/2` with `M₂ ≥ |d''|`) before it bisects, so no sign
//!   change wider than the time resolution is missed;
//! - piecewise-linear tables: one linear root per piece.
//!
//! Segments whose strains are the same function (to the rounding of the history's parameters,
//! e.g. segments `n` and `n + 10` of IPD peristalsis with `Δφ = 2π/10`) are *identical*: they
//! form one group, and the limit `p → ∞` of equal weights shares the grip equally between
//! them. [`lowest_segments`] sweeps the period once, keeping the current lowest group and the
//! first time another segment falls below it.

use crate::{KinematicsError, history::StrainHistory};

/// A sign change of `ε_i − ε_j` at `time`: `falling` when `ε_i` passes below `ε_j` there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    pub time: f64,
    pub falling: bool,
}

/// The crossings of two segments' strains over one period.
#[derive(Debug, Clone, PartialEq)]
pub enum Crossings {
    /// `ε_i ≡ ε_j` (equal to the rounding of the history's parameters).
    Identical,
    /// `ε_i − ε_j` never changes sign: `positive` when `ε_i ≥ ε_j` throughout.
    Never { positive: bool },
    /// The sign changes in `[0, T)`, sorted by time; falling and rising ones alternate, so the
    /// sign before the first one (and after the last one) is that of `first.falling`.
    At(Vec<Crossing>),
}

impl Crossings {
    /// Builds the list from sign changes recorded in time order over one period (times in
    /// `[0, T)`, not necessarily sorted after wrapping) and the sign at the start.
    pub fn from_changes(mut changes: Vec<Crossing>, positive_at_start: bool) -> Self {
        if changes.is_empty() {
            return Crossings::Never {
                positive: positive_at_start,
            };
        }
        changes.sort_by(|a, b| a.time.total_cmp(&b.time));
        Crossings::At(changes)
    }

    /// Whether `ε_i − ε_j ≥ 0` just after `t` (`t ∈ [0, T)`), counting a crossing within
    /// `delta` after `t` as already passed. `None` for identical segments.
    pub fn positive_after(&self, t: f64, delta: f64) -> Option<bool> {
        match self {
            Crossings::Identical => None,
            Crossings::Never { positive } => Some(*positive),
            Crossings::At(list) => {
                let k = list.partition_point(|c| c.time <= t + delta);
                Some(if k == 0 {
                    list[0].falling
                } else {
                    !list[k - 1].falling
                })
            }
        }
    }

    /// The first falling crossing strictly later than `t + delta` and before the period ends.
    pub fn next_fall(&self, t: f64, delta: f64) -> Option<f64> {
        match self {
            Crossings::At(list) => {
                let k = list.partition_point(|c| c.time <= t + delta);
                list[k..].iter().find(|c| c.falling).map(|c| c.time)
            }
            _ => None,
        }
    }
}

/// One interval of the lower envelope: on `[start, end)` the segments of `group` (0-based,
/// ascending; several only when their strains are identical) have the lowest strain.
#[derive(Debug, Clone, PartialEq)]
pub struct LowestInterval {
    pub start: f64,
    pub end: f64,
    pub group: Vec<usize>,
}

/// The time resolution of the envelope: crossings closer than this to an event are taken as
/// simultaneous with it (64 ulp of the period; a dip shorter than this is not resolved).
pub fn time_resolution(period: f64) -> f64 {
    64.0 * f64::EPSILON * period
}

/// The lower envelope of the strains over `[0, T)`: contiguous intervals, the first starting at
/// 0 and the last ending at `T`, each with the group of lowest segments.
///
/// At each change of the lowest group `g` at time `t`, a segment `k` cannot fall below `g`
/// before `t + (ε_k(t) − ε_g(t)) / (2R)`, `R ≥ sup |ε̇|` ([`StrainHistory::rate_bound`]); the
/// segments are visited in the order of that bound (a heap) and the crossings of a pair are
/// computed only while the bound is below the earliest switch found so far, so a change costs
/// one evaluation of the strains and `O(N)` heap work besides the few crossings needed. Fails
/// only if the number of changes exceeds what the pairwise crossings allow (a defect of a
/// history's [`StrainHistory::crossings`]).
pub fn lowest_segments(h: &dyn StrainHistory) -> Result<Vec<LowestInterval>, KinematicsError> {
    let n = h.segments();
    let period = h.period();
    let delta = time_resolution(period);
    let two_rate = 2.0 * h.rate_bound();
    // Piecewise histories (tables) can have two segments equal on a whole piece without being
    // identical: the limit of equal weights shares the grip there too. The sweep stops at
    // every breakpoint so that such a tie starts and ends at an event, and a segment level
    // with the lowest at an event joins the group when it is equal to it at 4 points of the
    // interval to the next event (inside one cubic or linear piece: equal throughout).
    let breakpoints = h.breakpoints();
    // the lowest segment just after 0
    let mut g = 0;
    for k in 1..n {
        if h.crossings(k, g).positive_after(0.0, delta) == Some(false) {
            g = k;
        }
    }
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let (mut e2, mut r2) = (vec![0.0; n], vec![0.0; n]);
    // identity classes found on the way (union–find), to complete every group at the end
    let mut parent: Vec<usize> = (0..n).collect();
    let mut out: Vec<LowestInterval> = Vec::new();
    let mut t = 0.0;
    // each change of the lowest group consumes a falling crossing of some pair (or a
    // breakpoint)
    let limit = 16 * n * n + 64 + breakpoints.len();
    let mut pending: Vec<(usize, f64)> = Vec::new();
    let mut level: Vec<usize> = Vec::new();
    for _ in 0..limit {
        h.eval(t, &mut e, &mut r);
        let noise = 8.0 * f64::EPSILON * e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let mut heap: std::collections::BinaryHeap<Earliest> = (0..n)
            .filter(|&k| k != g)
            .map(|k| {
                let gap = (e[k] - e[g] - noise).max(0.0);
                let bound = if gap == 0.0 { t } else { t + gap / two_rate };
                Earliest { bound, k }
            })
            .collect();
        let mut group = vec![g];
        pending.clear();
        level.clear();
        let mut t_next = breakpoints
            .iter()
            .copied()
            .find(|&b| b > t + delta)
            .unwrap_or(period);
        while let Some(Earliest { bound, k }) = heap.pop() {
            if !(bound <= t_next + delta) {
                break;
            }
            let c = h.crossings(k, g);
            if c == Crossings::Identical {
                group.push(k);
                union(&mut parent, k, g);
                continue;
            }
            if !breakpoints.is_empty() && (e[k] - e[g]).abs() <= noise {
                level.push(k);
            }
            if let Some(tau) = c.next_fall(t, delta) {
                pending.push((k, tau));
                t_next = t_next.min(tau);
            }
        }
        if !level.is_empty() {
            // equal to the lowest at t, t_next and two points between: tied on [t, t_next]
            let mut tied = vec![true; level.len()];
            for frac in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
                h.eval(t + frac * (t_next - t), &mut e2, &mut r2);
                let noise2 = 8.0 * f64::EPSILON * e2.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                for (j, &k) in level.iter().enumerate() {
                    tied[j] &= (e2[k] - e2[g]).abs() <= noise.max(noise2);
                }
            }
            group.extend(
                level
                    .iter()
                    .zip(&tied)
                    .filter(|(_, t)| **t)
                    .map(|(k, _)| *k),
            );
        }
        group.sort_unstable();
        match out.last_mut() {
            Some(last) if last.group == group => last.end = t_next,
            _ => out.push(LowestInterval {
                start: t,
                end: t_next,
                group,
            }),
        }
        if t_next >= period {
            return Ok(complete_groups(out, &mut parent));
        }
        // the lowest just after t_next, among the segments falling below g there
        let mut best = g;
        for &(k, tau) in &pending {
            if tau <= t_next + delta
                && h.crossings(k, best).positive_after(t_next, delta) == Some(false)
            {
                best = k;
            }
        }
        g = best;
        t = t_next;
    }
    Err(KinematicsError::InvalidParameter {
        name: "strain history",
        value: n as f64,
        allowed: "a history whose lowest segment changes finitely often (more changes than its pairwise crossings allow)",
    })
}

fn find(parent: &mut [usize], mut k: usize) -> usize {
    while parent[k] != k {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    k
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb)] = ra.min(rb);
    }
}

/// Every group with all the segments identical to one of its members. A group is collected
/// from the segments that could reach the lowest one before the next switch, so on a sliver
/// (two switches closer than the rounding of the strains, e.g. crossings at `t = 0` of
/// phases `nΔφ` rounded differently) an identical segment whose rounded strain is a few ulp
/// higher may be missing; its identity was seen on a longer interval. Adjacent intervals
/// that become equal are merged.
fn complete_groups(intervals: Vec<LowestInterval>, parent: &mut [usize]) -> Vec<LowestInterval> {
    let n = parent.len();
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); n];
    for k in 0..n {
        let root = find(parent, k);
        if root != k {
            members[root].push(k);
        }
    }
    let mut out: Vec<LowestInterval> = Vec::with_capacity(intervals.len());
    for mut iv in intervals {
        let mut roots: Vec<usize> = iv.group.iter().map(|&k| find(parent, k)).collect();
        roots.sort_unstable();
        roots.dedup();
        let extra = roots.iter().map(|&r| members[r].len() + 1).sum::<usize>();
        if extra > iv.group.len() {
            let mut g: Vec<usize> = iv.group.clone();
            for &r in &roots {
                g.push(r);
                g.extend_from_slice(&members[r]);
            }
            g.sort_unstable();
            g.dedup();
            iv.group = g;
        }
        match out.last_mut() {
            Some(last) if last.group == iv.group => last.end = iv.end,
            _ => out.push(iv),
        }
    }
    out
}

/// A heap entry: segment `k` cannot cross the lowest one before `bound` (min-heap on it).
struct Earliest {
    bound: f64,
    k: usize,
}

impl PartialEq for Earliest {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Earliest {}
impl PartialOrd for Earliest {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Earliest {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        // reversed: the smallest bound (then the smallest index) on top
        o.bound.total_cmp(&self.bound).then(o.k.cmp(&self.k))
    }
}

/// The sign changes of a smooth `d` on `[a, b]`, certified: `f(t) = (d(t), d'(t))` computed
/// to within `noise` (value) and `noise_rate` (derivative), `fa`, `fb` the values taken for
/// `d(a)`, `d(b)` (so that neighbouring pieces agree on their shared end), `m1 ≥ sup |d'|`
/// and `m2 ≥ sup |d''|` on `[a, b]`. Appends the changes in time order to `out`. A sub-interval is dropped only when it is proven root-free; it is
/// bisected only when `d` is proven monotone on it; otherwise it is halved, down to the time
/// resolution `resolution`, where a sign change between the ends is recorded at the middle.
pub fn certified_sign_changes(
    f: &dyn Fn(f64) -> (f64, f64),
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    (m1, m2): (f64, f64),
    (noise, noise_rate): (f64, f64),
    resolution: f64,
    out: &mut Vec<Crossing>,
) {
    bracket(
        f, a, fa, b, fb, m1, m2, noise, noise_rate, resolution, out, 0,
    );
}

#[allow(clippy::too_many_arguments)]
fn bracket(
    f: &dyn Fn(f64) -> (f64, f64),
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    m1: f64,
    m2: f64,
    noise: f64,
    noise_rate: f64,
    resolution: f64,
    out: &mut Vec<Crossing>,
    depth: usize,
) {
    let (pa, pb) = (fa >= 0.0, fb >= 0.0);
    // root-free: |d| cannot reach 0 between the ends with slope at most m1
    if pa == pb && fa.abs() + fb.abs() - 2.0 * noise > m1 * (b - a) {
        return;
    }
    let mid = 0.5 * (a + b);
    let (fm, dm) = f(mid);
    if dm.abs() - noise_rate > 0.5 * m2 * (b - a) {
        // d' keeps its sign on [a, b]: at most one root, present iff the ends differ in sign
        if pa != pb {
            out.push(Crossing {
                time: bisect(f, a, b, pa),
                falling: pa,
            });
        }
        return;
    }
    if b - a <= resolution || depth >= 200 || mid <= a || mid >= b {
        if pa != pb {
            out.push(Crossing {
                time: mid,
                falling: pa,
            });
        }
        return;
    }
    bracket(
        f,
        a,
        fa,
        mid,
        fm,
        m1,
        m2,
        noise,
        noise_rate,
        resolution,
        out,
        depth + 1,
    );
    bracket(
        f,
        mid,
        fm,
        b,
        fb,
        m1,
        m2,
        noise,
        noise_rate,
        resolution,
        out,
        depth + 1,
    );
}

/// Bisection of a sign change on `[a, b]` (`d(a) ≥ 0` iff `positive_at_a`), to the last bit.
fn bisect(f: &dyn Fn(f64) -> (f64, f64), mut a: f64, mut b: f64, positive_at_a: bool) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        if (f(mid).0 >= 0.0) == positive_at_a {
            a = mid;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn certified_bracketing_sees_close_roots() {
        // d(t) = (t − 0.3)(t − 0.3 − 1e-9)(t − 0.7): two roots 1e-9 apart and a third
        let f = |t: f64| {
            let (a, b, c) = (t - 0.3, t - 0.3 - 1e-9, t - 0.7);
            (a * b * c, b * c + a * c + a * b)
        };
        let mut out = Vec::new();
        // |d'| ≤ 3 on [0, 1] (a generous bound), |d''| ≤ 6
        certified_sign_changes(
            &f,
            (0.0, f(0.0).0),
            (1.0, f(1.0).0),
            (3.0, 6.0),
            (1e-16, 1e-16),
            1e-15,
            &mut out,
        );
        assert_eq!(out.len(), 3, "{out:?}");
        assert!(!out[0].falling && out[1].falling && !out[2].falling);
        assert!((out[0].time - 0.3).abs() < 1e-15);
        assert!((out[1].time - (0.3 + 1e-9)).abs() < 1e-15);
        assert!((out[2].time - 0.7).abs() < 1e-15);
    }

    #[test]
    fn positive_after_and_next_fall_follow_the_list() {
        let c = Crossings::At(vec![
            Crossing {
                time: 0.2,
                falling: true,
            },
            Crossing {
                time: 0.6,
                falling: false,
            },
        ]);
        assert_eq!(c.positive_after(0.0, 1e-12), Some(true));
        assert_eq!(c.positive_after(0.3, 1e-12), Some(false));
        assert_eq!(c.positive_after(0.2 - 1e-13, 1e-12), Some(false));
        assert_eq!(c.positive_after(0.9, 1e-12), Some(true));
        assert_eq!(c.next_fall(0.0, 1e-12), Some(0.2));
        assert_eq!(c.next_fall(0.2, 1e-12), None);
    }
}
