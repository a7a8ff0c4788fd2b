//! `--format table`: the summary a person reads. For a scenario of every command, the table's
//! title is the result's doc, its inputs and key results are the JSON's values to the bit
//! (arrays as their length and range), each with the unit and meaning of the committed schema
//! (`docs/schema/`), the notes are the JSON's sentences, and the last line says where the
//! full data is.

mod common;
use common::root;
use serde_json::Value;

const CASES: &[&[&str]] = &[
    &["run", "configs/fig4/smooth_p2.toml"],
    &["run", "configs/fig5/square_p10.toml"],
    &["run", "configs/peristalsis_n50.toml"],
    &["run", "configs/robot_log.toml"],
    &["run", "configs/fig6_gait_n15.toml"],
    &["run", "configs/fig9_periodic.toml"],
    &[
        "gait",
        "--segments",
        "10",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--band",
        "3",
        "--direction",
        "left",
    ],
    &[
        "gait",
        "--segments",
        "6000",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--summary",
    ],
    &["run", "configs/fang_n25.toml"],
    &["run", "configs/optimize_n10.toml"],
    &["run", "configs/load_curve.toml"],
];

fn stdout(args: &[&str]) -> String {
    let out = common::bin()
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The property schema of a dotted path, `$ref`s resolved, with the field's own doc and unit.
fn property<'a>(schema: &'a Value, path: &str) -> (&'a Value, String, String) {
    let resolve = |s: &'a Value| -> &'a Value {
        match s.get("$ref").and_then(Value::as_str) {
            Some(r) => &schema["$defs"][r.trim_start_matches("#/$defs/")],
            None => s,
        }
    };
    let mut object = schema;
    let mut prop = &Value::Null;
    for part in path.split('.') {
        prop = object["properties"]
            .get(part)
            .unwrap_or_else(|| panic!("{path} is not in the schema"));
        object = resolve(prop);
    }
    let doc = prop["description"].as_str().unwrap_or("");
    let meaning = one_line(doc.split("\n\n").next().unwrap());
    let unit = prop["x-unit"].as_str().unwrap_or("").to_string();
    (prop, meaning, unit)
}

fn at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |v, p| v.get(p))
}

fn count(v: &Value) -> usize {
    v.as_object()
        .unwrap()
        .values()
        .map(|x| if x.is_object() { 1 + count(x) } else { 1 })
        .sum()
}

fn numbers(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        x => out.push(x.as_f64().unwrap()),
    }
}

/// Checks that `text` (the value shown, then the unit and meaning) shows the JSON value `v`
/// and returns what follows the value.
fn check_value<'t>(text: &'t str, v: &Value, what: &str) -> &'t str {
    match v {
        Value::Array(a) => {
            let mut xs = Vec::new();
            numbers(v, &mut xs);
            let (shape, rest) = text.split_once(' ').unwrap();
            let n: usize = match a.first() {
                Some(Value::Array(inner)) => {
                    assert_eq!(
                        shape,
                        format!("{} × {}", a.len(), inner.len())
                            .split(' ')
                            .next()
                            .unwrap()
                    );
                    let rest = rest.strip_prefix("× ").unwrap();
                    let (cols, _) = rest.split_once(' ').unwrap();
                    assert_eq!(cols.parse::<usize>().unwrap(), inner.len(), "{what}");
                    a.len() * inner.len()
                }
                _ => shape.parse().unwrap(),
            };
            assert_eq!(n, xs.len(), "{what}: {text}");
            if xs.is_empty() {
                return text.split_once("values").unwrap().1;
            }
            let range = &text[text.find('[').unwrap() + 1..text.find(']').unwrap()];
            let (lo, hi) = range.split_once(", ").unwrap();
            let min = xs.iter().copied().fold(f64::INFINITY, f64::min);
            let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(
                lo.parse::<f64>().unwrap().to_bits(),
                min.to_bits(),
                "{what}: {text}"
            );
            assert_eq!(
                hi.parse::<f64>().unwrap().to_bits(),
                max.to_bits(),
                "{what}: {text}"
            );
            &text[text.find(']').unwrap() + 1..]
        }
        Value::Number(n) => {
            let (shown, rest) = text.split_once(' ').unwrap_or((text, ""));
            if n.is_f64() {
                let x: f64 = shown.parse().unwrap_or_else(|_| panic!("{what}: {text}"));
                assert_eq!(x.to_bits(), n.as_f64().unwrap().to_bits(), "{what}: {text}");
            } else {
                assert_eq!(shown, n.to_string(), "{what}");
            }
            rest
        }
        Value::String(s) => text
            .strip_prefix(s.as_str())
            .unwrap_or_else(|| panic!("{what}: {text}")),
        Value::Bool(b) => text.strip_prefix(&b.to_string()).unwrap(),
        other => panic!("{what}: {other}"),
    }
}

#[test]
fn the_table_shows_key_numbers_with_meaning_and_units() {
    for args in CASES {
        let table = stdout(args);
        let mut json_args = args.to_vec();
        json_args.extend(["--format", "json"]);
        let json: Value = serde_json::from_str(&stdout(&json_args)).unwrap();
        let command = json["command"].as_str().unwrap();
        let schema: Value = serde_json::from_str(
            &std::fs::read_to_string(root().join(format!("docs/schema/{command}.json"))).unwrap(),
        )
        .unwrap();
        let lines: Vec<&str> = table.lines().collect();
        let title = one_line(
            schema["description"]
                .as_str()
                .unwrap()
                .split("\n\n")
                .next()
                .unwrap(),
        );
        assert_eq!(
            lines[0],
            format!("peristalsis {command}: {title}"),
            "{args:?}"
        );
        // the inputs, each the JSON's value
        for item in lines[1].trim().split(", ") {
            let (k, shown) = item.split_once(" = ").unwrap();
            let rest = check_value(shown, at(&json, k).unwrap(), k);
            assert!(rest.is_empty(), "{args:?}: {item}");
        }
        assert_eq!(lines[2], "");
        let mut rows = 0;
        for line in lines[3..].iter().take_while(|l| l.starts_with("  ")) {
            let line = line.strip_prefix("  ").expect("a row is indented");
            let (key, rest) = line.split_once(' ').unwrap();
            let value = at(&json, key).unwrap_or_else(|| panic!("{args:?}: {key} not in the JSON"));
            let after = check_value(rest.trim_start(), value, key).trim();
            let (_, meaning, unit) = property(&schema, key);
            let after = if unit.is_empty() || unit == "1" {
                after
            } else {
                after
                    .strip_prefix(unit.as_str())
                    .unwrap_or_else(|| panic!("{key}: unit {unit} in {after}"))
                    .trim()
            };
            assert_eq!(after, meaning, "{args:?}: {key}");
            rows += 1;
        }
        assert!(rows >= 4, "{args:?}: {table}");
        let rest = &lines[3 + rows..];
        for note in rest.iter().filter(|l| l.starts_with("note (")) {
            let (key, text) = note["note (".len()..].split_once("): ").unwrap();
            assert_eq!(json[key].as_str(), Some(text), "{args:?}");
        }
        for key in ["warning", "nonlinear_note"] {
            if let Some(s) = json[key].as_str() {
                assert!(
                    table.contains(&format!("note ({key}): {s}\n")),
                    "{args:?}: {key}"
                );
            }
        }
        assert_eq!(
            lines.last().copied(),
            Some(
                format!(
                    "Full data: --format json (all {} fields; their meanings and units: `peristalsis schema {command}`, docs/outputs.md), --out DIR (summary.json and the CSV tables)",
                    count(&json)
                )
                .as_str()
            ),
            "{args:?}"
        );
    }
}
