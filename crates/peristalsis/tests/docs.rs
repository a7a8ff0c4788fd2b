//! `docs/outputs.md` is generated from the results' doc comments (through their schemas): the
//! committed file is what the code generates now.

use std::path::Path;

#[test]
fn outputs_md_is_up_to_date() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/outputs.md");
    let text = peristalsis::results::outputs_markdown();
    if std::env::var_os("PERISTALSIS_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == text,
        "docs/outputs.md is stale: run PERISTALSIS_BLESS=1 cargo test -p peristalsis --test docs"
    );
}

/// Every field of every result is listed with its unit, in the order of the JSON.
#[test]
fn outputs_md_lists_every_field() {
    let text = peristalsis::results::outputs_markdown();
    for command in peristalsis::scenario::COMMANDS {
        let section = text
            .split(&format!("\n## `{command}`\n"))
            .nth(1)
            .unwrap_or_else(|| panic!("no section for {command}"));
        let section = section.split("\n## ").next().unwrap();
        let schema = peristalsis::results::schema(command).unwrap();
        let mut at = 0;
        for f in peristalsis::results::fields(&schema) {
            let row = format!("\n| `{}`", f.path);
            let i = section[at..]
                .find(&row)
                .unwrap_or_else(|| panic!("{command}: {} missing or out of order", f.path));
            at += i + row.len();
            let line = section[at..].lines().next().unwrap();
            if !f.unit.is_empty() {
                assert!(line.contains(&format!("`{}`", f.unit)), "{command}: {line}");
            }
        }
    }
}
