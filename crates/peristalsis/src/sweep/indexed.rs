//! Grid axes on one segment of a heterogeneous body (issue 20): `"mus.1" = [1, 2, 5]`,
//! `"lengths.K"`, `"ps.K"` set segment K's value; the other segments keep the scenario's list,
//! or its one value, or the scalar (`length`, `p`, `mu`; μ = 1 for `gait`) on every segment.
//! A list built from the scalar `length` or `p` replaces it (the two are exclusive).

use super::command::Command;

/// The per-segment options an indexed axis may name, and their scalar counterparts.
const LISTS: [(&str, &str); 3] = [("lengths", "length"), ("mus", "mu"), ("ps", "p")];

/// `("mus", 1)` of `mus.1`; `None` for a key without a dot. Errors for a dotted key that is
/// not `LIST.K`, K ≥ 1, or names a list the command does not have.
pub(super) fn parse(command: Command, key: &str) -> Option<Result<(&'static str, usize), String>> {
    let (base, index) = key.split_once('.')?;
    let Some(&(list, _)) = LISTS.iter().find(|(l, _)| *l == base) else {
        return Some(Err(format!(
            "`{key}`: an indexed grid key is LIST.K with LIST one of lengths, mus, ps"
        )));
    };
    if !matches!(
        command,
        Command::Gait | Command::Simulate | Command::Optimize | Command::LoadCurve
    ) {
        return Some(Err(format!(
            "`{key}`: `{}` has no option `{list}` (heterogeneous bodies are for gait, simulate, optimize and load-curve)",
            command.name()
        )));
    }
    Some(match index.parse::<usize>() {
        Ok(0) => Err(format!(
            "`{key}`: segment 0 is not a segment: segments are numbered from 1"
        )),
        Ok(k) => Ok((list, k)),
        Err(_) => Err(format!(
            "`{key}`: `{index}` is not a segment number (an integer ≥ 1)"
        )),
    })
}

/// The number of segments a table gives: `segments`, or the length of `amplitudes`.
pub(super) fn segments_of(t: &toml::Table) -> Option<usize> {
    match t.get("segments") {
        Some(toml::Value::Integer(n)) if *n >= 0 => Some(*n as usize),
        _ => match t.get("amplitudes") {
            Some(toml::Value::Array(a)) => Some(a.len()),
            _ => None,
        },
    }
}

/// Sets segment `k` of `list` to `v` in the table of a point (module docs).
pub(super) fn set(
    t: &mut toml::Table,
    list: &str,
    k: usize,
    v: &toml::Value,
) -> Result<(), String> {
    let scalar = LISTS
        .iter()
        .find(|(l, _)| *l == list)
        .map(|(_, s)| *s)
        .unwrap_or("");
    let n = segments_of(t)
        .ok_or_else(|| format!("`{list}.{k}` needs the number of segments: give `segments`"))?;
    if k > n {
        return Err(format!(
            "`{list}.{k}`: segment {k} is not a segment of this body: segments are numbered 1 to {n}"
        ));
    }
    let mut values = match t.get(list) {
        Some(toml::Value::Array(a)) if a.len() == 1 => vec![a[0].clone(); n],
        Some(toml::Value::Array(a)) => a.clone(),
        Some(one) => vec![one.clone(); n],
        None => {
            let fill = match t.get(scalar) {
                Some(x) => x.clone(),
                None if list == "mus" => toml::Value::Float(1.0),
                None => {
                    return Err(format!(
                        "`{list}.{k}` needs the other segments' values: give `{list}` or `{scalar}`"
                    ));
                }
            };
            vec![fill; n]
        }
    };
    if values.len() != n {
        return Err(format!(
            "`{list}.{k}`: `{list}` has {} values, segments is {n}",
            values.len()
        ));
    }
    values[k - 1] = v.clone();
    if list != "mus" {
        t.remove(scalar);
    }
    t.insert(list.to_string(), toml::Value::Array(values));
    Ok(())
}
