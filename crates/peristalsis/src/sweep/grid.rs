//! The grid: an axis is an option name and its values, from literal numbers and generators
//! (`range`, `linspace`, `logspace`, `list`), checked as they are expanded (sizes against the
//! room the earlier axes leave, NaN and repeated values); the numbers as the CSV writes them.

use crate::output::fmt_num;

/// One axis of the grid: its option name and values.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) name: String,
    pub(super) values: Vec<toml::Value>,
    /// Built from a logspace only: drawn on a log scale.
    pub(super) log: bool,
}

pub(super) fn text_of(v: &toml::Value) -> String {
    match v {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(x) => fmt_num(*x),
        other => other.to_string(),
    }
}

pub(super) fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

fn int_of(v: &toml::Value, what: &str) -> Result<i64, String> {
    match v {
        toml::Value::Integer(i) => Ok(*i),
        other => Err(format!("{what} must be an integer, found {other}")),
    }
}

fn float_of(v: &toml::Value, what: &str) -> Result<f64, String> {
    match number(v) {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(format!("{what} must be a finite number, found {v}")),
    }
}

/// The most points a sweep may have (and so the most values of one axis).
pub const MAX_POINTS: usize = 100_000_000;

/// The values of one generator table; more than `room` of them is an error (checked before
/// they are made).
fn generator(t: &toml::Table, room: usize) -> Result<(Vec<toml::Value>, bool), String> {
    const KINDS: &str = "`range = [from, to]` or `[from, to, step]`, `linspace = [from, to, points]`, `logspace = [from, to, points]`, `list = [..]`";
    if t.len() != 1 {
        let keys: Vec<&String> = t.keys().collect();
        return Err(format!(
            "a generator has exactly one of {KINDS}; found keys {keys:?}"
        ));
    }
    let (kind, v) = t.iter().next().expect("one key");
    let arr = match v {
        toml::Value::Array(a) => a,
        other => return Err(format!("`{kind}` must be an array, found {other}")),
    };
    match kind.as_str() {
        "range" => {
            if !(arr.len() == 2 || arr.len() == 3) {
                return Err(format!(
                    "range = [from, to] or [from, to, step]; found {} entries",
                    arr.len()
                ));
            }
            let from = int_of(&arr[0], "range: from")?;
            let to = int_of(&arr[1], "range: to")?;
            let step = if arr.len() == 3 {
                int_of(&arr[2], "range: step")?
            } else {
                1
            };
            if step <= 0 {
                return Err(format!("range: step = {step} must be ≥ 1"));
            }
            if from > to {
                return Err(format!(
                    "range [{from}, {to}] is reversed (empty): from must be ≤ to"
                ));
            }
            // in i128: `to − from` overflows i64 for bounds of opposite signs
            let count = (to as i128 - from as i128) / step as i128 + 1;
            if count > room as i128 {
                return Err(format!(
                    "range [{from}, {to}] has {count} values: too many (the grid has a limit of {MAX_POINTS} points; {room} values of this axis fit beside the axes before it)"
                ));
            }
            // from + i·step lies in [from, to], but i·step alone may not fit an i64
            Ok((
                (0..count)
                    .map(|i| toml::Value::Integer((from as i128 + i * step as i128) as i64))
                    .collect(),
                false,
            ))
        }
        "linspace" | "logspace" => {
            if arr.len() != 3 {
                return Err(format!(
                    "{kind} = [from, to, points]; found {} entries",
                    arr.len()
                ));
            }
            let from = float_of(&arr[0], &format!("{kind}: from"))?;
            let to = float_of(&arr[1], &format!("{kind}: to"))?;
            let n = int_of(&arr[2], &format!("{kind}: points"))?;
            if n < 2 {
                return Err(format!(
                    "{kind}: points = {n} must be ≥ 2 (use a list for one value)"
                ));
            }
            if n as u64 > room as u64 {
                return Err(format!(
                    "{kind}: points = {n}: too many (the grid has a limit of {MAX_POINTS} points; {room} values of this axis fit beside the axes before it)"
                ));
            }
            if !(from < to) {
                return Err(format!(
                    "{kind} [{from}, {to}] is reversed or empty: from must be < to"
                ));
            }
            let log = kind == "logspace";
            if log && !(from > 0.0) {
                return Err(format!(
                    "logspace needs positive bounds; from = {from} (put 0 in a literal list beside it: [0.0, {{ logspace = [...] }}])"
                ));
            }
            let last = (n - 1) as f64;
            let vals = (0..n)
                .map(|i| {
                    let x = if i == 0 {
                        from
                    } else if i == n - 1 {
                        to
                    } else if log {
                        10f64.powf(from.log10() + (to.log10() - from.log10()) * i as f64 / last)
                    } else {
                        from + (to - from) * i as f64 / last
                    };
                    toml::Value::Float(x)
                })
                .collect();
            Ok((vals, log))
        }
        "list" => {
            if arr.is_empty() {
                return Err("list = [] is empty".into());
            }
            let vals = arr
                .iter()
                .map(|v| match v {
                    toml::Value::Integer(_) | toml::Value::Float(_) => Ok(v.clone()),
                    other => Err(format!("list entries must be numbers, found {other}")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok((vals, false))
        }
        other => Err(format!("unknown generator `{other}`; allowed: {KINDS}")),
    }
}

/// One axis of at most `max` values.
pub(super) fn axis(name: &str, v: &toml::Value, max: usize) -> Result<Axis, String> {
    let (values, log) = match v {
        toml::Value::Table(t) => generator(t, max)?,
        toml::Value::Array(items) => {
            let mut values = Vec::new();
            let mut log = false;
            for item in items {
                match item {
                    toml::Value::Integer(_) | toml::Value::Float(_) => values.push(item.clone()),
                    toml::Value::Table(t) => {
                        let (v, l) = generator(t, max.saturating_sub(values.len()))?;
                        log |= l;
                        values.extend(v);
                    }
                    other => {
                        return Err(format!(
                            "axis entries are numbers or generator tables, found {other}"
                        ));
                    }
                }
            }
            (values, log)
        }
        other => {
            return Err(format!(
                "an axis is an array of values and generators or a generator table \
                 (e.g. {{ range = [3, 250] }}); found {other}"
            ));
        }
    };
    if values.is_empty() {
        return Err("the axis is empty".into());
    }
    if values.len() > max {
        return Err(format!(
            "{} values: too many (at most {max} fit here)",
            values.len()
        ));
    }
    // the first entry that is NaN or repeats an earlier one (numerically: 3 = 3.0, 0.0 = -0.0),
    // found in O(n log n): entries sorted by value then position, the second of each run of
    // equal values is a repeat of the first
    let nan = values
        .iter()
        .position(|x| number(x).is_some_and(f64::is_nan));
    let mut order: Vec<(f64, usize)> = values
        .iter()
        .enumerate()
        .filter_map(|(i, x)| number(x).filter(|f| !f.is_nan()).map(|f| (f + 0.0, i)))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let repeat = order
        .windows(2)
        .enumerate()
        .filter(|(r, w)| w[0].0 == w[1].0 && (*r == 0 || order[r - 1].0 != w[0].0))
        .map(|(_, w)| (w[1].1, w[0].1))
        .min();
    match (nan, repeat) {
        (Some(n), r) if r.is_none_or(|(i, _)| n < i) => {
            return Err("NaN is not a grid value".into());
        }
        (_, Some((i, j))) => {
            return Err(format!(
                "value {} appears twice (entries {} and {}); each grid point must be distinct",
                text_of(&values[i]),
                j + 1,
                i + 1
            ));
        }
        _ => {}
    }
    Ok(Axis {
        name: name.to_string(),
        values,
        log,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators() {
        let t: toml::Table = toml::from_str(
            "a = { range = [3, 9, 3] }\nb = [0.0, { logspace = [0.01, 100.0, 5] }]\nc = { linspace = [0.0, 1.0, 5] }",
        )
        .unwrap();
        let a = axis("a", &t["a"], MAX_POINTS).unwrap();
        assert_eq!(
            a.values.iter().map(text_of).collect::<Vec<_>>(),
            ["3", "6", "9"]
        );
        let b = axis("b", &t["b"], MAX_POINTS).unwrap();
        let bv: Vec<f64> = b.values.iter().map(|v| number(v).unwrap()).collect();
        assert_eq!(bv[0], 0.0);
        assert_eq!(bv[1], 0.01);
        assert_eq!(bv[5], 100.0);
        for (x, e) in bv[1..].iter().zip([1e-2, 1e-1, 1.0, 1e1, 1e2]) {
            assert!((x / e - 1.0).abs() < 1e-14, "{x} vs {e}");
        }
        assert!(b.log);
        let c = axis("c", &t["c"], MAX_POINTS).unwrap();
        let cv: Vec<f64> = c.values.iter().map(|v| number(v).unwrap()).collect();
        assert_eq!(cv, [0.0, 0.25, 0.5, 0.75, 1.0]);
    }

    #[test]
    fn bad_axes_are_refused_with_the_reason() {
        for (text, needle) in [
            ("a = { range = [9, 3] }", "reversed"),
            ("a = { range = [3, 9, 0] }", "step"),
            ("a = { logspace = [0.0, 1.0, 5] }", "positive"),
            ("a = { logspace = [-1.0, 1.0, 5] }", "positive"),
            ("a = { linspace = [1.0, 0.0, 5] }", "reversed"),
            ("a = { linspace = [0.0, 1.0, 1] }", "≥ 2"),
            ("a = []", "empty"),
            ("a = { list = [] }", "empty"),
            ("a = [1.0, 1.0]", "twice"),
            ("a = { ranges = [1, 2] }", "unknown generator"),
            ("a = \"x\"", "axis"),
        ] {
            let t: toml::Table = toml::from_str(text).unwrap();
            let e = axis("a", &t["a"], MAX_POINTS).unwrap_err();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }

    /// Fuzz harness, by review (FUZZING.md): `to − from` overflowed i64 for bounds of
    /// opposite signs (a panic with overflow checks, a wrong "axis is empty" without), and so
    /// could `i · step`.
    #[test]
    fn ranges_with_bounds_of_opposite_signs() {
        let t: toml::Table = toml::from_str(
            "a = { range = [-9223372036854775808, 9223372036854775807] }\n\
             b = { range = [-9000000000000000000, 9000000000000000000, 9000000000000000000] }",
        )
        .unwrap();
        let e = axis("a", &t["a"], MAX_POINTS).unwrap_err();
        assert!(e.contains("18446744073709551616 values: too many"), "{e}");
        let b = axis("b", &t["b"], MAX_POINTS).unwrap();
        let bv: Vec<String> = b.values.iter().map(text_of).collect();
        assert_eq!(bv, ["-9000000000000000000", "0", "9000000000000000000"]);
    }

    /// The first NaN or repeated entry, by the pairwise scan the O(n log n) search replaced.
    fn pairwise(values: &[toml::Value]) -> Option<String> {
        for (i, x) in values.iter().enumerate() {
            if number(x).is_some_and(f64::is_nan) {
                return Some("NaN is not a grid value".into());
            }
            if let Some(j) = values[..i].iter().position(|y| number(y) == number(x)) {
                return Some(format!(
                    "value {} appears twice (entries {} and {}); each grid point must be distinct",
                    text_of(x),
                    j + 1,
                    i + 1
                ));
            }
        }
        None
    }

    /// Fuzz finding (`sweep`): the repeat check compared every pair of values (a range of
    /// 30000 took 80 s in the fuzz build); the sorted search must report what the scan did.
    #[test]
    fn repeats_and_nan_are_reported_as_the_pairwise_scan_did() {
        let pool = [
            toml::Value::Integer(3),
            toml::Value::Float(3.0),
            toml::Value::Float(0.0),
            toml::Value::Float(-0.0),
            toml::Value::Integer(0),
            toml::Value::Float(f64::NAN),
            toml::Value::Float(2.5),
            toml::Value::Integer(-7),
        ];
        // every sequence of up to 4 entries from the pool
        let mut seqs: Vec<Vec<usize>> = vec![vec![]];
        let mut checked = 0;
        for _ in 0..4 {
            seqs = seqs
                .iter()
                .flat_map(|s| (0..pool.len()).map(move |k| [s.clone(), vec![k]].concat()))
                .collect();
            for s in &seqs {
                let values: Vec<toml::Value> = s.iter().map(|&k| pool[k].clone()).collect();
                let got = axis("a", &toml::Value::Array(values.clone()), MAX_POINTS).err();
                assert_eq!(got, pairwise(&values), "{values:?}");
                checked += 1;
            }
        }
        assert_eq!(checked, 8 + 64 + 512 + 4096);
        // and a long axis, repeating its 3rd value at the end
        let t: toml::Table = toml::from_str("a = [{ range = [0, 999999] }, 2]").unwrap();
        let e = axis("a", &t["a"], MAX_POINTS).unwrap_err();
        assert!(
            e.contains("value 2 appears twice (entries 3 and 1000001)"),
            "{e}"
        );
    }
}
