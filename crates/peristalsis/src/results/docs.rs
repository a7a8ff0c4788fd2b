//! The fields of a result schema as rows (path, type, unit, meaning): what `docs/outputs.md`
//! lists and the `--format table` summary looks up.

use serde_json::{Map, Value};

/// One field of a result, nested ones as `ipd.rho` (`start_results[].name` inside an array).
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// `ipd.rho`.
    pub path: String,
    /// The JSON type, as a person reads it (`number`, `array of integer`, `"right" | "left"`).
    pub ty: String,
    /// Whether the value is a number or an array of numbers (then `unit` is not empty).
    pub numeric: bool,
    /// The `x-unit` of the field (`""` when it has none).
    pub unit: String,
    /// The doc comment: its first paragraph is the short meaning.
    pub description: String,
    /// Whether every result has it (otherwise it appears only where its doc says).
    pub required: bool,
}

impl Field {
    /// The first paragraph of the description, on one line.
    pub fn meaning(&self) -> String {
        let first = self.description.split("\n\n").next().unwrap_or("");
        first.split_whitespace().collect::<Vec<_>>().join(" ")
    }
}

/// `#/$defs/Name` resolved against the root schema.
fn resolve<'a>(root: &'a Value, s: &'a Value) -> &'a Value {
    match s.get("$ref").and_then(Value::as_str) {
        Some(r) => r
            .strip_prefix("#/$defs/")
            .and_then(|name| root.get("$defs")?.get(name))
            .map(|d| resolve(root, d))
            .unwrap_or(s),
        None => s,
    }
}

/// The type of a (resolved) schema, for people.
fn type_name(root: &Value, s: &Value) -> String {
    let s = resolve(root, s);
    if let Some(c) = s.get("const") {
        return c.to_string();
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .map(Value::to_string)
            .collect::<Vec<_>>()
            .join(" | ");
    }
    if let Some(alts) = s
        .get("oneOf")
        .or_else(|| s.get("anyOf"))
        .and_then(Value::as_array)
    {
        return alts
            .iter()
            .map(|a| type_name(root, a))
            .collect::<Vec<_>>()
            .join(" | ");
    }
    match s.get("type").and_then(Value::as_str) {
        Some("array") => match s.get("items") {
            Some(items) => format!("array of {}", type_name(root, items)),
            None => "array".into(),
        },
        Some(t) => t.to_string(),
        None => "any".into(),
    }
}

/// Whether a (resolved) schema is a number, an array of numbers or a number-or-text like `p`.
fn is_numeric(root: &Value, s: &Value) -> bool {
    let s = resolve(root, s);
    match s.get("type").and_then(Value::as_str) {
        Some("number" | "integer") => true,
        Some("array") => s.get("items").is_some_and(|i| is_numeric(root, i)),
        _ => s
            .get("anyOf")
            .and_then(Value::as_array)
            .is_some_and(|alts| alts.iter().any(|a| is_numeric(root, a))),
    }
}

fn collect(root: &Value, object: &Value, prefix: &str, out: &mut Vec<Field>) {
    let object = resolve(root, object);
    let empty = Map::new();
    let props = object
        .get("properties")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    let required: Vec<&str> = object
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    for (name, p) in props {
        let path = format!("{prefix}{name}");
        let text = |key: &str| {
            p.get(key)
                .or_else(|| resolve(root, p).get(key))
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string()
        };
        let r = resolve(root, p);
        let items = r.get("items").map(|i| resolve(root, i));
        out.push(Field {
            ty: type_name(root, p),
            numeric: is_numeric(root, p),
            unit: text("x-unit"),
            description: text("description"),
            required: required.contains(&name.as_str()),
            path: path.clone(),
        });
        if r.get("properties").is_some() {
            collect(root, r, &format!("{path}."), out);
        } else if let Some(items) = items.filter(|i| i.get("properties").is_some()) {
            collect(root, items, &format!("{path}[]."), out);
        }
    }
}

/// Every field of a result schema, in the order of the JSON (keys sorted), each nested field
/// after its object.
pub fn fields(schema: &Value) -> Vec<Field> {
    let mut out = Vec::new();
    collect(schema, schema, "", &mut out);
    out
}

/// `docs/outputs.md`: the units, then every field of every command's result with its type,
/// unit and meaning, from the same doc comments as the schemas and the table.
pub fn outputs_markdown() -> String {
    let mut s = String::from(
        "# Outputs\n\n\
         <!-- generated from the doc comments of crates/peristalsis/src/results/ by \
         `PERISTALSIS_BLESS=1 cargo test -p peristalsis --test docs`; do not edit -->\n\n\
         What each command's JSON result (`--format json`, `--out DIR` → `summary.json`) holds. \
         Keys are printed sorted; a field marked *optional* appears only when its meaning says. \
         The JSON Schema of each result is `docs/schema/COMMAND.json` \
         (`peristalsis schema COMMAND`).\n\n## Units\n\n\
         Inputs carry no units: every length is in the unit of the input `length`, every time \
         in that of the period, and the results follow.\n\n| unit | meaning |\n|---|---|\n",
    );
    for (u, meaning) in super::UNITS {
        let u = if u.is_empty() { "(none)" } else { u };
        s.push_str(&format!("| `{u}` | {meaning} |\n"));
    }
    for command in crate::scenario::COMMANDS {
        let schema = super::schema(command).expect("every command has a result");
        let title = schema
            .get("description")
            .and_then(Value::as_str)
            .unwrap_or("")
            .split("\n\n")
            .next()
            .unwrap_or("")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        s.push_str(&format!(
            "\n## `{command}`\n\n{title}\n\n| field | type | unit | meaning |\n|---|---|---|---|\n"
        ));
        for f in fields(&schema) {
            let optional = if f.required { "" } else { " *optional*" };
            let description = f
                .description
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ")
                .replace('|', "\\|");
            s.push_str(&format!(
                "| `{}`{optional} | {} | {} | {description} |\n",
                f.path,
                f.ty.replace('|', "\\|"),
                if f.unit.is_empty() {
                    String::new()
                } else {
                    format!("`{}`", f.unit)
                },
            ));
        }
    }
    s
}
