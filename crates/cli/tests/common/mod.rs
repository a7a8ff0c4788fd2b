//! Helpers shared by the end-to-end tests of the `peristalsis` binary (each test file is its
//! own crate and uses a subset of them).
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_peristalsis"))
}

/// Runs the binary with `args`.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("spawn peristalsis")
}

/// Runs the binary with `args` and asserts that it succeeded.
pub fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The one JSON object a successful run prints on stdout.
pub fn json(args: &[&str]) -> Value {
    serde_json::from_slice(&ok(args).stdout).expect("one JSON object on stdout")
}

/// The number at `key` of `v`, or a panic naming the key.
pub fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// The workspace root (where `configs/` is).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the binary with `args` and asserts a clear failure: non-zero exit, no panic, every
/// needle in the message, no NaN or null on stdout. Returns the message.
pub fn fails_with(args: &[&str], needles: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(
        !stdout.contains("NaN") && !stdout.contains("null"),
        "{args:?}: {stdout}"
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: message lacks `{n}`: {err}");
    }
    err
}
