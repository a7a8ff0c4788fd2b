//! The binary's shell conveniences: `--quiet` and `completions SHELL`.

mod common;
use common::{fails_with, ok, run};

const GAIT: &[&str] = &[
    "gait",
    "--segments",
    "6",
    "--length",
    "1",
    "--p",
    "3",
    "--w",
    "1",
    "--format",
    "json",
];

/// `--quiet` (global, before or after the subcommand) changes nothing on stdout, leaves stderr
/// empty on success, and still prints errors, with the failure's exit status.
#[test]
fn quiet_keeps_stdout_and_errors() {
    let plain = ok(GAIT);
    for at in [0, GAIT.len()] {
        let mut args: Vec<&str> = GAIT.to_vec();
        args.insert(at, "--quiet");
        let quiet = ok(&args);
        assert_eq!(quiet.stdout, plain.stdout, "{args:?}");
        assert!(
            quiet.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&quiet.stderr)
        );
    }
    let mut bad: Vec<&str> = GAIT.to_vec();
    bad[4] = "-1";
    bad.insert(0, "-q");
    let err = fails_with(&bad, &["length", "-1"]);
    assert!(err.starts_with("error"), "{err}");
}

/// `completions SHELL` prints a script for each shell clap_complete knows that names every
/// subcommand and an option of each; an unknown shell is refused with the choices.
#[test]
fn completions_name_every_subcommand() {
    let commands = [
        "wave",
        "simulate",
        "gait",
        "fang",
        "optimize",
        "load-curve",
        "sweep",
        "merge",
        "run",
        "reproduce",
        "animate",
        "schema",
        "serve",
    ];
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = ok(&["completions", shell]);
        let script = String::from_utf8(out.stdout).expect("UTF-8 script");
        for c in commands {
            assert!(script.contains(c), "{shell}: {c} missing");
        }
        for option in ["segments", "phase-step", "periods", "resume"] {
            assert!(script.contains(option), "{shell}: --{option} missing");
        }
    }
    let out = run(&["completions", "tcsh"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bash") && err.contains("zsh"), "{err}");
}
