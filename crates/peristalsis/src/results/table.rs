//! `--format table`: a result as a person reads it. The command and its inputs on one line,
//! then the key results, one a line, each with its unit and meaning (the field docs of
//! [`super`]); arrays shortened to their length and range; the notes; and where the full data is.

use super::docs::{Field, fields};
use crate::output::fmt_num;
use serde_json::{Map, Value};

/// A value as the table shows it: numbers in the shortest form that reads back to the same
/// bits, arrays as `N values in [min, max]` (the full array is in the JSON).
fn shown(v: &Value) -> String {
    fn numbers(v: &Value, out: &mut Vec<f64>) -> usize {
        match v {
            Value::Array(a) => a.iter().map(|x| numbers(x, out)).sum(),
            Value::Number(n) => {
                out.extend(n.as_f64());
                1
            }
            _ => 1,
        }
    }
    match v {
        Value::Number(n) if n.is_f64() => n.as_f64().map(fmt_num).unwrap_or_default(),
        Value::Number(n) => n.to_string(),
        Value::String(s) => s.clone(),
        Value::Array(a) => {
            let mut xs = Vec::new();
            let count = numbers(v, &mut xs);
            let shape = match a.first() {
                Some(Value::Array(inner)) => format!("{} × {}", a.len(), inner.len()),
                _ => format!("{count}"),
            };
            let word = if count == 1 { "value" } else { "values" };
            if xs.len() == count && count > 0 {
                let (lo, hi) = xs
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                        (l.min(*x), h.max(*x))
                    });
                let all_int = a.iter().all(|x| x.is_u64() || x.is_i64());
                if all_int {
                    format!("{shape} {word} in [{}, {}]", lo as i64, hi as i64)
                } else {
                    format!("{shape} {word} in [{}, {}]", fmt_num(lo), fmt_num(hi))
                }
            } else {
                format!("{shape} {word}")
            }
        }
        other => other.to_string(),
    }
}

/// An input as the table's first line shows it: a short flat list (at most 8 entries, the
/// per-segment values of a small body) in full, `[1.0, 2.0, inf]`; anything else as [`shown`].
fn shown_input(v: &Value) -> String {
    match v {
        Value::Array(a) if a.len() <= 8 && a.iter().all(|x| !x.is_array() && !x.is_object()) => {
            let items: Vec<String> = a.iter().map(shown).collect();
            format!("[{}]", items.join(", "))
        }
        other => shown(other),
    }
}

/// The value at a dotted path (`ipd.rho`).
fn at<'a>(summary: &'a Map<String, Value>, path: &str) -> Option<&'a Value> {
    let mut parts = path.split('.');
    let mut v = summary.get(parts.next()?)?;
    for p in parts {
        v = v.get(p)?;
    }
    Some(v)
}

/// The table text of a result summary (its `command` says which result it is). A summary
/// whose command has no result type is shown key by key.
pub fn table(summary: &Map<String, Value>) -> String {
    let command = summary.get("command").and_then(Value::as_str).unwrap_or("");
    let (Some(layout), Some(schema)) = (super::layout(command), super::schema(command)) else {
        return summary
            .iter()
            .map(|(k, v)| format!("{k}  {}\n", shown(v)))
            .collect();
    };
    let docs = fields(&schema);
    let doc = |path: &str| docs.iter().find(|f| f.path == path);
    let title = schema
        .get("description")
        .and_then(Value::as_str)
        .and_then(|d| d.split("\n\n").next())
        .map(|d| d.split_whitespace().collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    let mut s = format!("peristalsis {command}: {title}\n");
    let inputs: Vec<String> = layout
        .inputs
        .iter()
        .filter_map(|k| at(summary, k).map(|v| format!("{k} = {}", shown_input(v))))
        .collect();
    s.push_str(&format!("  {}\n\n", inputs.join(", ")));
    let rows: Vec<(&str, String, &Field)> = layout
        .key
        .iter()
        .filter_map(|k| Some((*k, shown(at(summary, k)?), doc(k)?)))
        .collect();
    let kw = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    // the value column fits the numbers; an array's `N values in [min, max]` runs past it
    let vw = rows
        .iter()
        .map(|r| r.1.chars().count())
        .filter(|&w| w <= 24)
        .max()
        .unwrap_or(0);
    let unit = |f: &Field| match f.unit.as_str() {
        "1" => String::new(),
        u => u.to_string(),
    };
    let uw = rows
        .iter()
        .map(|r| unit(r.2).chars().count())
        .max()
        .unwrap_or(0);
    for (k, v, f) in &rows {
        let line = if v.chars().count() <= vw {
            format!("  {k:<kw$}  {v:<vw$}  {:<uw$}  {}", unit(f), f.meaning())
        } else {
            let after = format!("{}  {}", unit(f), f.meaning());
            format!("  {k:<kw$}  {v}  {}", after.trim_start())
        };
        s.push_str(line.trim_end());
        s.push('\n');
    }
    for k in layout.notes {
        if let Some(Value::String(note)) = at(summary, k) {
            s.push_str(&format!("note ({k}): {note}\n"));
        }
    }
    s.push_str(&format!(
        "\nFull data: --format json (all {} fields; their meanings and units: `peristalsis schema {command}`, docs/outputs.md), --out DIR (summary.json and the CSV tables)\n",
        count(summary)
    ));
    s
}

/// The number of fields of a summary, nested ones counted one by one.
fn count(summary: &Map<String, Value>) -> usize {
    summary
        .values()
        .map(|v| match v {
            Value::Object(m) => 1 + count(m),
            _ => 1,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn arrays_are_shortened_to_length_and_range() {
        assert_eq!(shown(&json!([0.5, -2.0, 3.25])), "3 values in [-2.0, 3.25]");
        assert_eq!(shown(&json!([3, 1, 2])), "3 values in [1, 3]");
        assert_eq!(
            shown(&json!([[1.0, 2.0], [0.5, 4.0]])),
            "2 × 2 values in [0.5, 4.0]"
        );
        assert_eq!(shown(&json!([])), "0 values");
        assert_eq!(shown(&json!(0.1)), "0.1");
        assert_eq!(shown(&json!(7)), "7");
    }

    #[test]
    fn short_input_lists_are_shown_in_full() {
        assert_eq!(shown_input(&json!([1.0, 2.5, "inf"])), "[1.0, 2.5, inf]");
        assert_eq!(shown_input(&json!([2])), "[2]");
        assert_eq!(shown_input(&json!([])), "[]");
        let long: Vec<f64> = (0..9).map(f64::from).collect();
        assert_eq!(shown_input(&json!(long)), "9 values in [0.0, 8.0]");
    }
}
