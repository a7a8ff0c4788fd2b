//! Heterogeneous bodies at the front ends (issue 20): the options `lengths`, `mus`, `ps` and
//! `passive` of `gait`, `simulate`, `optimize` and `load-curve`, checked and turned into a
//! `peristalsis_dynamics::Body`.
//!
//! Each of `lengths`, `mus`, `ps` is one value (all segments) or `N` values (segment `n` at
//! position `n`); `passive` lists segment numbers `1..=N` whose strain is identically zero.
//! `length` and `lengths` (and `p` and `ps`) are exclusive; `mus` replaces the scalar `mu`
//! where a command has one (`gait` has none: its `μ` is 1). A body whose values are all equal
//! (for `gait` with `μ = 1`) and that has no passive segment *is* the scalar crawler: it is
//! resolved to the scalar options ([`Resolved::Scalar`]) and computed by the same code, so its
//! output has the same bits as `--length L --p P`.
//!
//! Ranges: the lengths and the coefficients must each span at most [`MAX_RATIO`] (max/min).
//! The friction weights `c_n = μ_n L_n (1+ε_n)^{1−p_n}` of the body's eq. (11)
//! (`peristalsis_dynamics::body`) enter `V` and `D` as ratios; beyond 10¹² one segment
//! anchors the body to within the rounding of the others (a head 10²⁰⁰× stickier gives
//! `V ≈ 0` exactly in f64, and every gait a zero displacement), and the dense pencil's
//! Cholesky factor loses every digit. Refused up front, naming the option and the segments.

use crate::args::PValue;
use crate::scenario::{Source, describe};
use crate::{Error, Result};
use peristalsis_dynamics::{Body, DynamicsError};

/// The largest ratio max/min allowed among the lengths, and among the coefficients.
pub const MAX_RATIO: f64 = 1e12;

/// The body options of one command, as parsed.
pub struct BodyOptions<'a> {
    pub segments: usize,
    pub length: Option<f64>,
    pub lengths: &'a [f64],
    /// The command's scalar `μ` (`None`: the command has none, `μ = 1`).
    pub mu: Option<f64>,
    pub mus: &'a [f64],
    pub p: Option<PValue>,
    pub ps: &'a [PValue],
    pub passive: &'a [usize],
}

/// A checked body: the scalar crawler, or a heterogeneous body.
#[derive(Debug, Clone)]
pub enum Resolved {
    /// Equal values, `μ` the scalar's, no passive segment: the command's scalar options.
    Scalar { length: f64, p: PValue, mu: f64 },
    /// Anything else.
    Body(Body),
}

/// Whether any body option is given.
pub fn given(lengths: &[f64], mus: &[f64], ps: &[PValue], passive: &[usize]) -> bool {
    !(lengths.is_empty() && mus.is_empty() && ps.is_empty() && passive.is_empty())
}

/// `1 value` / `2 values`.
fn count(n: usize) -> String {
    if n == 1 {
        "1 value".into()
    } else {
        format!("{n} values")
    }
}

/// One value for all segments or `n`, expanded to `n`.
fn expand<T: Copy>(values: &[T], key: &str, n: usize, src: Option<&Source>) -> Result<Vec<T>> {
    match values.len() {
        1 => Ok(vec![values[0]; n]),
        m if m == n => Ok(values.to_vec()),
        m => Err(Error::invalid(
            src,
            key,
            format!(
                "{key} has {}, segments is {n}: give one value (all segments) or {} (one per segment)",
                count(m),
                count(n)
            ),
        )),
    }
}

/// The scalar or the list of one quantity; `scalar_key`/`list_key` are exclusive.
fn either<T: Copy>(
    scalar: Option<T>,
    list: &[T],
    scalar_key: &str,
    list_key: &str,
    n: usize,
    src: Option<&Source>,
) -> Result<Vec<T>> {
    match (scalar, list.is_empty()) {
        (Some(_), false) => Err(Error::invalid_at(
            format!(
                "{} and {}",
                describe(src, scalar_key),
                describe(src, list_key)
            ),
            scalar_key,
            format!(
                "give one of them, {scalar_key} (one value for all segments) or {list_key} (one value or one per segment)"
            ),
        )),
        (Some(x), true) => Ok(vec![x; n]),
        (None, false) => expand(list, list_key, n, src),
        (None, true) => Err(Error::invalid_at(
            match src {
                None => format!("option --{scalar_key}"),
                Some(s) => s.path.display().to_string(),
            },
            scalar_key,
            format!(
                "missing {scalar_key}: give {scalar_key} (one value for all segments) or {list_key} (one per segment)"
            ),
        )),
    }
}

/// A number as messages show it: the shortest text that reads back to it (`1e200`, `-1`).
fn num(x: f64) -> String {
    if x.is_finite() && x == x.trunc() && x.abs() < 1e16 {
        format!("{x}")
    } else if x.is_finite() && (x.abs() >= 1e16 || x.abs() < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Finite and `> 0` for every entry, and the range within [`MAX_RATIO`].
fn check_positive(values: &[f64], key: &str, symbol: &str, src: Option<&Source>) -> Result<()> {
    if let Some(i) = values.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(Error::invalid(
            src,
            key,
            format!(
                "segment {}: {symbol} = {} is not allowed ({symbol} > 0, finite)",
                i + 1,
                num(values[i])
            ),
        ));
    }
    let (mut lo, mut hi) = (0, 0);
    for (i, x) in values.iter().enumerate() {
        if *x < values[lo] {
            lo = i;
        }
        if *x > values[hi] {
            hi = i;
        }
    }
    let ratio = values[hi] / values[lo];
    if ratio > MAX_RATIO {
        return Err(Error::invalid(
            src,
            key,
            format!(
                "{symbol} ranges from {} (segment {}) to {} (segment {}), a ratio of {ratio:.3e}; at most {MAX_RATIO:e} is allowed (beyond, one segment's friction weight μ_n L_n swamps the others' in f64: the body is anchored to rounding and the gait's matrices lose every digit)",
                num(values[lo]),
                lo + 1,
                num(values[hi]),
                hi + 1
            ),
        ));
    }
    Ok(())
}

/// Checks the passive segment numbers: each in `1..=n`, at most once, not all.
fn check_passive(passive: &[usize], n: usize, src: Option<&Source>) -> Result<()> {
    let mut seen = vec![false; n];
    for &s in passive {
        if s == 0 || s > n {
            return Err(Error::invalid(
                src,
                "passive",
                format!(
                    "segment {s} is not a segment of this body: segments are numbered 1 to {n}"
                ),
            ));
        }
        if seen[s - 1] {
            return Err(Error::invalid(
                src,
                "passive",
                format!("segment {s} is listed twice: list each passive segment once"),
            ));
        }
        seen[s - 1] = true;
    }
    if !passive.is_empty() && passive.len() == n {
        return Err(Error::invalid(
            src,
            "passive",
            format!(
                "all {n} segments are passive: at least one must be actuated (with every strain zero the body cannot move)"
            ),
        ));
    }
    Ok(())
}

/// Checks the body options and resolves them (module docs). Errors name the option (CLI) or
/// the key with its line (TOML), the segment, what was given and what is allowed.
pub fn resolve(o: &BodyOptions, src: Option<&Source>) -> Result<Resolved> {
    let n = o.segments;
    if n == 0 {
        return Err(Error::invalid(
            src,
            "segments",
            "segments = 0 is not allowed: an integer N ≥ 1",
        ));
    }
    let lengths = either(o.length, o.lengths, "length", "lengths", n, src)?;
    let ps = either(o.p, o.ps, "p", "ps", n, src)?;
    let scalar_mu = o.mu.unwrap_or(1.0);
    let mus = if o.mus.is_empty() {
        vec![scalar_mu; n]
    } else {
        expand(o.mus, "mus", n, src)?
    };
    let length_key = if o.lengths.is_empty() {
        "length"
    } else {
        "lengths"
    };
    let mu_key = if o.mus.is_empty() { "mu" } else { "mus" };
    let p_key = if o.ps.is_empty() { "p" } else { "ps" };
    check_positive(&lengths, length_key, "L", src)?;
    check_positive(&mus, mu_key, "μ", src)?;
    if let Some(i) = ps.iter().position(|p| p.0.is_nan() || p.0 < 0.0) {
        return Err(Error::invalid(
            src,
            p_key,
            format!(
                "segment {}: p = {} is not allowed (p in [0, ∞]; inf for the limit)",
                i + 1,
                ps[i].0
            ),
        ));
    }
    check_passive(o.passive, n, src)?;
    let equal = |v: &[f64]| v.iter().all(|x| *x == v[0]);
    let pv: Vec<f64> = ps.iter().map(|p| p.0).collect();
    // equal coefficients are the scalar `mu` of a command that has one (`mus = [2, 2]` is
    // `mu = 2`); `gait` has none, its scalar crawler is μ = 1
    let scalar_mus = equal(&mus) && (o.mu.is_some() || mus[0] == scalar_mu);
    if o.passive.is_empty() && equal(&lengths) && equal(&pv) && scalar_mus {
        return Ok(Resolved::Scalar {
            length: lengths[0],
            p: ps[0],
            mu: mus[0],
        });
    }
    Body::new(n, lengths, mus, pv, o.passive)
        .map(Resolved::Body)
        .map_err(|e| explain(e, src, o))
}

/// A dynamics error about the body, blamed on the option it comes from.
pub fn explain(e: DynamicsError, src: Option<&Source>, o: &BodyOptions) -> Error {
    let key = match &e {
        DynamicsError::MixedGripLimit { .. } => {
            if o.ps.is_empty() {
                "passive"
            } else {
                "ps"
            }
        }
        DynamicsError::PassiveOutOfRange { .. } | DynamicsError::PassiveRepeated { .. } => {
            "passive"
        }
        DynamicsError::InvalidSegmentParameter { name, .. }
        | DynamicsError::SegmentCount { name, .. } => *name,
        _ => return Error::from(e),
    };
    Error::invalid(src, key, e)
}

/// The body's values for the results: `(lengths, mus, ps, passive)`.
pub fn arrays(body: &Body) -> (Vec<f64>, Vec<f64>, Vec<PValue>, Vec<usize>) {
    (
        body.lengths().to_vec(),
        body.mus().to_vec(),
        body.exponents().iter().map(|e| PValue(e.p())).collect(),
        body.passive_segments(),
    )
}

/// The `length` a result reports for a body: the mean reference length `Σ L_n / N`.
pub fn mean_length(body: &Body) -> f64 {
    body.total_length() / body.segments() as f64
}

/// The `p` a result reports for a body: the largest exponent among the actuated segments
/// (`Body::representative_law`).
pub fn representative_p(body: &Body) -> PValue {
    PValue(body.representative_law().p())
}

/// `L = 1, 2, 1; μ = 5, 1, 1; p = 3; passive 2` for `--format table`: a list where the values
/// differ, one value where they are equal.
pub fn describe_body(body: &Body) -> String {
    fn list(v: &[String]) -> String {
        if v.iter().all(|x| *x == v[0]) {
            v[0].clone()
        } else {
            v.join(", ")
        }
    }
    let f = |v: &[f64]| -> Vec<String> { v.iter().map(|x| crate::output::fmt_num(*x)).collect() };
    let ps: Vec<String> = body
        .exponents()
        .iter()
        .map(|e| {
            if e.p().is_infinite() {
                "inf".to_string()
            } else {
                crate::output::fmt_num(e.p())
            }
        })
        .collect();
    let mut s = format!(
        "L = {}; μ = {}; p = {}",
        list(&f(body.lengths())),
        list(&f(body.mus())),
        list(&ps)
    );
    let passive = body.passive_segments();
    if !passive.is_empty() {
        let p: Vec<String> = passive.iter().map(|x| x.to_string()).collect();
        s.push_str(&format!("; passive {}", p.join(", ")));
    }
    s
}
