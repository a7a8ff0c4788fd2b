//! The README's quick start prints what the README says: each `$ peristalsis …` line of its
//! `console` blocks is run from the workspace root and its stdout compared with the lines
//! that follow it, byte for byte. The install section names the workspace's `rust-version`.

mod common;
use common::root;

fn section<'a>(readme: &'a str, title: &str) -> &'a str {
    let start = readme
        .find(&format!("\n## {title}\n"))
        .unwrap_or_else(|| panic!("README has no section {title}"));
    let rest = &readme[start + 1..];
    match rest[3..].find("\n## ") {
        Some(end) => &rest[..end + 4],
        None => rest,
    }
}

#[test]
fn quick_start_prints_what_the_readme_says() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert_eq!(
        console_blocks(section(&readme, "Quick start")),
        3,
        "the quick start has three commands"
    );
}

#[test]
fn heterogeneous_bodies_prints_what_the_readme_says() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert_eq!(console_blocks(section(&readme, "Heterogeneous bodies")), 1);
}

/// Runs every `$ peristalsis …` line of the `console` blocks of `quick` and compares its stdout
/// with the lines after it; returns how many commands ran.
fn console_blocks(quick: &str) -> usize {
    let mut commands = 0;
    for block in quick.split("```console\n").skip(1) {
        let block = block.split("\n```").next().unwrap();
        let mut lines = block.lines().peekable();
        while let Some(line) = lines.next() {
            let cmd = line
                .strip_prefix("$ peristalsis ")
                .expect("a block starts with $ peristalsis");
            let mut expected = String::new();
            while let Some(l) = lines.next_if(|l| !l.starts_with("$ ")) {
                expected.push_str(l);
                expected.push('\n');
            }
            let args: Vec<&str> = cmd.split_whitespace().collect();
            let out = common::bin()
                .args(&args)
                .current_dir(root())
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{cmd}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert_eq!(
                String::from_utf8(out.stdout).unwrap(),
                expected,
                "README: $ peristalsis {cmd}"
            );
            commands += 1;
        }
    }
    commands
}

#[test]
fn install_names_the_minimum_rust_version() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let manifest = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let version = manifest
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = \""))
        .and_then(|v| v.strip_suffix('"'))
        .expect("rust-version in the workspace manifest");
    let install = section(&readme, "Install");
    assert!(
        install.contains("cargo install --path crates/cli"),
        "{install}"
    );
    assert!(
        install.contains(&format!("Rust {version} or newer")),
        "{install}"
    );
    // the two main commands stay at the top
    let two = section(&readme, "The two commands");
    assert!(
        two.contains("cargo run --release -- reproduce") && two.contains("cargo test --workspace")
    );
}
