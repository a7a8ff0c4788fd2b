//! The JSON Schema of each command's result: the committed `docs/schema/COMMAND.json` are what
//! the code generates, and real results of every command — every shipped scenario and variants
//! that bring out the optional fields — validate against them (an independent validator, the
//! `jsonschema` crate); each schema property occurs in some result, and a broken result fails.

use peristalsis::results::{schema, schema_text};
use peristalsis::scenario::{COMMANDS, Scenario, Source};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn committed_schemas_are_generated() {
    let dir = root().join("docs/schema");
    let bless = std::env::var_os("PERISTALSIS_BLESS").is_some();
    for command in COMMANDS {
        let path = dir.join(format!("{command}.json"));
        let text = schema_text(command).unwrap();
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &text).unwrap();
        }
        let committed =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            committed == text,
            "{} is stale: run PERISTALSIS_BLESS=1 cargo test -p peristalsis --test schema",
            path.display()
        );
    }
}

/// Inline scenarios that bring out what the shipped ones do not.
const VARIANTS: &[&str] = &[
    "command = \"gait\"\nsegments = 4\nlengths = [1, 2, 1, 1]\nmus = [3, 1, 1, 1]\np = 3\nw = 1\npassive = [4]",
    "command = \"simulate\"\nsegments = 3\nlengths = [1, 2, 1]\nmus = 2\nps = [2, 3, 2]\namplitude = 0.1\nphase-step = 1\nperiod = 1\nperiods = 1\npassive = [2]",
    "command = \"wave\"\nshape = \"fourier\"\ncos = [0.3, 0.1]\nsin = [0.0, 0.05]\nspeed = 1.0\nlength = 1.0\np = 10\nt-end = 2.0\nsamples = 21",
    "command = \"wave\"\nshape = \"smooth\"\namplitude = 0.3\nspeed = -1.0\nlength = 1.0\nwavelength = 0.5\np = 0.5\nt-end = 2.0\nforce = 0.01\nsamples = 21",
    "command = \"simulate\"\nlength = 1.0\np = 100\namplitudes = [0.07, 0.08, 0.07]\nphases = [0.0, 1.0, 2.0]\nmeans = [0.01, 0.0, 0.0]\nperiod = 1.0\nperiods = 2",
    "command = \"simulate\"\nsegments = 6\nlength = 1.0\np = 0.5\namplitude = 0.3\nphase-step = 0.0\nperiod = 1.0\nperiods = 2",
    "command = \"gait\"\nsegments = 10\nlength = 1.0\np = 100\nw = 1.0\nband = 3\ndirection = \"left\"",
    "command = \"gait\"\nsegments = 40\nlength = 1.0\np = 100\nw = 1.0\nband = 2\nsummary = true",
    "command = \"gait\"\nsegments = 12\nlength = 1.0\np = 2\nw = 1.0\na = \"identity\"\nb = \"dissipation\"",
    "command = \"gait\"\nsegments = 6000\nlength = 1.0\np = 100\nw = 1.0\nsummary = true",
    "command = \"optimize\"\nsegments = 4\nlength = 1.0\np = 100\nw = 1.0\ncost = 0.5\nharmonics = 1\nperiod = 1.0\nmargin = 0.1\nforce = -0.01",
    "command = \"optimize\"\nsegments = 4\nlengths = [1.5, 1, 1, 1]\nmus = [3, 1, 1, 1]\np = 3\nw = 1.0\ncost = 0.1\nharmonics = 1\npassive = [1]",
    "command = \"load-curve\"\nlengths = [0.05, 0.05, 0.05, 0.05, 0.05, 0.08]\nmus = [1, 1, 1, 1, 1, 2]\np = 20\ngait-csv = \"../../configs/data/robot_log.csv\"\ninterpolation = \"linear\"\nperiod = 2.0\npoints = 5",
];

/// Properties that no case here brings out (each with the reason).
const NOT_COVERED: &[&str] = &[
    // a start of the optimiser that fails: none of the small problems has one
    "optimize:start_results[].failure",
];

fn results() -> Vec<(String, Value)> {
    let mut sources: Vec<Source> = Vec::new();
    for dir in ["configs", "configs/fig4", "configs/fig5"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            let src = Source::read(&f).unwrap();
            if !src.text.lines().any(|l| l.trim() == "[grid]") {
                sources.push(src);
            }
        }
    }
    sources.extend(VARIANTS.iter().map(|t| Source::inline(*t)));
    sources
        .iter()
        .map(|src| {
            let scenario = Scenario::parse(src).unwrap();
            let summary = scenario
                .compute(Some(src), false)
                .unwrap_or_else(|e| panic!("{}: {e}", src.path.display()))
                .summary;
            (scenario.name().to_string(), Value::Object(summary))
        })
        .collect()
}

/// `a.b` and `a[].b` paths of every key of a JSON value.
fn paths(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{prefix}{k}");
                out.insert(p.clone());
                match x {
                    Value::Object(_) => paths(x, &format!("{p}."), out),
                    Value::Array(a) => {
                        for item in a.iter().filter(|i| i.is_object()) {
                            paths(item, &format!("{p}[]."), out);
                        }
                    }
                    _ => {}
                }
            }
        }
        _ => unreachable!(),
    }
}

#[test]
fn every_result_validates_against_its_schema() {
    let results = results();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    for command in COMMANDS {
        let schema = schema(command).unwrap();
        let validator = jsonschema::validator_for(&schema).unwrap();
        let mine: Vec<&Value> = results
            .iter()
            .filter(|(c, _)| c == command)
            .map(|(_, v)| v)
            .collect();
        assert!(!mine.is_empty(), "no result of {command}");
        for v in &mine {
            let errors: Vec<String> = validator.iter_errors(v).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{command}: {errors:#?}\n{v}");
            let mut p = BTreeSet::new();
            paths(v, "", &mut p);
            seen.extend(p.into_iter().map(|p| format!("{command}:{p}")));
        }
        // every property of the schema occurs in some result
        for f in peristalsis::results::fields(&schema) {
            let key = format!("{command}:{}", f.path);
            assert!(
                seen.contains(&key) || NOT_COVERED.contains(&key.as_str()),
                "{key} occurs in no result: cover it or list it in NOT_COVERED"
            );
        }
    }
}

#[test]
fn a_broken_result_fails_validation() {
    let src = Source::inline("command = \"gait\"\nsegments = 8\nlength = 1.0\np = 100\nw = 1.0");
    let good = Value::Object(
        Scenario::parse(&src)
            .unwrap()
            .compute(Some(&src), false)
            .unwrap()
            .summary,
    );
    let validator = jsonschema::validator_for(&schema("gait").unwrap()).unwrap();
    assert!(validator.is_valid(&good));
    let broken = |f: &dyn Fn(&mut Value)| {
        let mut v = good.clone();
        f(&mut v);
        !validator.is_valid(&v)
    };
    assert!(broken(&|v| {
        v.as_object_mut().unwrap().remove("eigenvalue");
    }));
    assert!(broken(&|v| v["segments"] = serde_json::json!(8.5)));
    assert!(broken(&|v| v["unknown_key"] = serde_json::json!(1)));
    assert!(broken(&|v| v["solver"] = serde_json::json!("magic")));
    assert!(broken(&|v| v["ipd"]["rho"] = serde_json::json!("0.1")));
    assert!(broken(&|v| v["moduli"] = serde_json::json!([0.1, "x"])));
    assert!(broken(&|v| v["command"] = serde_json::json!("wave")));
}
