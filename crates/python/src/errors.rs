//! `peristalsis.Error` and the library's messages as a Python caller reads them: the library
//! names an option the way the command line spells it (`option --phase-step`, `--band`), the
//! Python caller wrote `phase_step=`, so the message names `phase_step`.

use pyo3::create_exception;
use pyo3::exceptions::{PyUserWarning, PyValueError};
use pyo3::prelude::*;

create_exception!(
    peristalsis,
    Error,
    PyValueError,
    "A computation refused its input or failed; the message is the library's, naming the \
     argument as Python spells it (`segments`, `phase_step`)."
);

create_exception!(
    peristalsis,
    PeristalsisWarning,
    PyUserWarning,
    "Something the caller should know that is not part of the result (e.g. two independent \
     computations agreeing less than requested, or sweep points that failed)."
);

/// `peristalsis.Error` with the library's message (its whole chain, as the command line
/// prints it after `error: `), in Python's spelling. An error about an option the caller
/// passed (the library's [`peristalsis::Error::Invalid`] at `option --KEY`) names the
/// argument from its key, ``argument `phase_step`: …``, and only the rest of the message is
/// rewritten (the same text [`pythonize`] makes of the whole).
pub fn error(e: impl Into<anyhow::Error>, function: &str, names: &[String]) -> PyErr {
    let e: anyhow::Error = e.into();
    // the keys `options` reads whole after `option --` (lower-case kebab names)
    let plain = |k: &str| {
        k.starts_with(|c: char| c.is_ascii_lowercase())
            && !k.ends_with('-')
            && k != "help"
            && k.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
    };
    if let Some(peristalsis::Error::Invalid { key, at, message }) = e.downcast_ref()
        && at.strip_prefix("option --") == Some(key.as_str())
        && plain(key)
        && e.chain().count() == 1
    {
        return Error::new_err(format!(
            "argument `{}`: {}",
            key.replace('-', "_"),
            pythonize(message, function, names)
        ));
    }
    Error::new_err(pythonize(&format!("{e:#}"), function, names))
}

/// `peristalsis.Error` with a message already in Python's spelling.
pub fn message(text: impl Into<String>) -> PyErr {
    Error::new_err(text.into())
}

/// Rewrites the command line's spelling of options into Python's, outside back-quoted spans
/// (which quote commands to run, e.g. `peristalsis sweep FILE --resume`):
/// `option --phase-step` → ``argument `phase_step` ``, `--band` → `` `band` ``, `see --help` →
/// `see help(peristalsis.gait)`; and the TOML spelling of the arguments `names` (Python
/// spelling, e.g. `samples_per_period`) anywhere: `samples-per-period = 0` →
/// `samples_per_period = 0`.
pub fn pythonize(text: &str, function: &str, names: &[String]) -> String {
    let text = options(text, function);
    names
        .iter()
        .filter(|n| n.contains('_'))
        .fold(text, |t, n| replace_word(&t, &n.replace('_', "-"), n))
}

/// `from` replaced by `to` where it stands as a whole name (not inside a longer one).
fn replace_word(text: &str, from: &str, to: &str) -> String {
    let is_name = |c: char| c.is_ascii_alphanumeric() || c == '-' || c == '_';
    let mut out = String::with_capacity(text.len());
    let mut last = 0;
    for (i, _) in text.match_indices(from) {
        let before = text[..i].chars().next_back();
        let after = text[i + from.len()..].chars().next();
        if before.is_some_and(is_name) || after.is_some_and(is_name) {
            continue;
        }
        out.push_str(&text[last..i]);
        out.push_str(to);
        last = i + from.len();
    }
    out.push_str(&text[last..]);
    out
}

fn options(text: &str, function: &str) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let mut quoted = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if c == '`' {
            quoted = !quoted;
            out.push(c);
            rest = &rest[1..];
            continue;
        }
        if !quoted {
            let (prefix, after) = if let Some(after) = rest.strip_prefix("option --") {
                ("argument ", after)
            } else if let Some(after) = rest.strip_prefix("--") {
                ("", after)
            } else {
                ("", "")
            };
            let name_len = after
                .find(|ch: char| !(ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '-'))
                .unwrap_or(after.len());
            let starts_word = out
                .chars()
                .next_back()
                .is_none_or(|p| p.is_whitespace() || "(,;[".contains(p));
            if name_len > 0 && starts_word && after.as_bytes()[0].is_ascii_lowercase() {
                let name = after[..name_len].trim_end_matches('-');
                if name == "help" {
                    out.push_str(&format!("help(peristalsis.{function})"));
                } else {
                    out.push_str(prefix);
                    out.push('`');
                    out.push_str(&name.replace('-', "_"));
                    out.push('`');
                }
                rest = &after[name.len()..];
                continue;
            }
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}
