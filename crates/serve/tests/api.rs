//! The JSON API against a server on an ephemeral loopback port: every command answers the
//! library's `Scenario::compute` summary of the same scenario written as TOML, byte for byte;
//! bad JSON, unknown keys, invalid values, refused paths, the body limit, the caps, the time
//! limit, the bound on concurrent computations and concurrent requests.

mod support;

use peristalsis::output::summary_json;
use peristalsis::scenario::{Scenario, Source};
use peristalsis_serve::Limits;
use serde_json::{Value, json};
use std::time::Duration;
use support::{request, run, server, start};

/// What `peristalsis run` prints as JSON for the TOML scenario `toml` (the library's summary).
fn library(toml: &str) -> String {
    faer::set_global_parallelism(faer::Par::Seq);
    let src = Source::inline(toml);
    let s = Scenario::parse(&src).unwrap();
    summary_json(&s.compute(Some(&src), false).unwrap().summary).unwrap()
}

fn same_as_library(scenario: Value, toml: &str) {
    let a = run(server(), &scenario);
    assert_eq!(a.status, 200, "{}", a.body);
    assert_eq!(a.content_type, "application/json");
    assert_eq!(
        a.body,
        library(toml),
        "the API and the library differ for {scenario}"
    );
}

#[test]
fn gait_is_the_library_summary_to_the_byte() {
    same_as_library(
        json!({"command": "gait", "segments": 15, "length": 1, "p": 100, "w": 1}),
        "command = \"gait\"\nsegments = 15\nlength = 1.0\np = 100\nw = 1.0\n",
    );
    // the periodic crawler, a band, non-default costs
    same_as_library(
        json!({"command": "gait", "segments": 40, "length": 0.5, "p": 0, "w": 0.3, "periodic": true}),
        "command = \"gait\"\nsegments = 40\nlength = 0.5\np = 0\nw = 0.3\nperiodic = true\n",
    );
    // p = ∞ where the command has it
    same_as_library(
        json!({"command": "simulate", "segments": 6, "length": 1, "p": "inf", "amplitude": 0.2,
               "phase-step": 1, "period": 1, "periods": 2}),
        "command = \"simulate\"\nsegments = 6\nlength = 1\np = \"inf\"\namplitude = 0.2\nphase-step = 1\nperiod = 1\nperiods = 2\n",
    );
    same_as_library(
        json!({"command": "gait", "segments": 12, "length": 1, "p": 2.5, "w": 1, "b": "identity", "band": 3, "cost": 0.1}),
        "command = \"gait\"\nsegments = 12\nlength = 1\np = 2.5\nw = 1\nb = \"identity\"\nband = 3\ncost = 0.1\n",
    );
}

#[test]
fn simulate_wave_fang_optimize_load_curve_are_the_library_summaries() {
    same_as_library(
        json!({"command": "simulate", "segments": 10, "length": 1, "p": 100, "amplitude": 0.3,
               "phase-step": 0.6283185307179586, "period": 1, "periods": 5}),
        "command = \"simulate\"\nsegments = 10\nlength = 1\np = 100\namplitude = 0.3\nphase-step = 0.6283185307179586\nperiod = 1\nperiods = 5\n",
    );
    same_as_library(
        json!({"command": "simulate", "length": 1, "p": 3, "amplitudes": [0.1, 0.2, 0.15],
               "phases": [0.0, 1.0, 2.0], "period": 2, "periods": 3, "force": 0.01}),
        "command = \"simulate\"\nlength = 1\np = 3\namplitudes = [0.1, 0.2, 0.15]\nphases = [0.0, 1.0, 2.0]\nperiod = 2\nperiods = 3\nforce = 0.01\n",
    );
    same_as_library(
        json!({"command": "wave", "shape": "smooth", "amplitude": 0.6, "speed": 1.5, "length": 1,
               "p": 2, "t-end": 4, "samples": 101}),
        "command = \"wave\"\nshape = \"smooth\"\namplitude = 0.6\nspeed = 1.5\nlength = 1\np = 2\nt-end = 4\nsamples = 101\n",
    );
    same_as_library(
        json!({"command": "fang", "segments": 8, "length": 1, "p": 100,
               "amplitude": 0.0009765625, "period": 2, "starts": 2}),
        "command = \"fang\"\nsegments = 8\nlength = 1.0\np = 100\namplitude = 0.0009765625\nperiod = 2.0\nstarts = 2\n",
    );
    same_as_library(
        json!({"command": "optimize", "segments": 4, "length": 1, "p": 100, "w": 1, "cost": 1,
               "harmonics": 2}),
        "command = \"optimize\"\nsegments = 4\nlength = 1\np = 100\nw = 1\ncost = 1\nharmonics = 2\n",
    );
    same_as_library(
        json!({"command": "load-curve", "segments": 6, "length": 1, "p": 100, "amplitude": 0.2,
               "phase-step": 0.5, "period": 1, "points": 3}),
        "command = \"load-curve\"\nsegments = 6\nlength = 1\np = 100\namplitude = 0.2\nphase-step = 0.5\nperiod = 1\npoints = 3\n",
    );
}

#[test]
fn format_csv_and_table_answer_what_run_prints() {
    let toml = "command = \"gait\"\nsegments = 7\nlength = 1\np = 100\nw = 1\n";
    let src = Source::inline(toml);
    let c = Scenario::parse(&src)
        .unwrap()
        .compute(Some(&src), true)
        .unwrap();
    let a = run(
        server(),
        &json!({"command": "gait", "segments": 7, "length": 1, "p": 100, "w": 1, "format": "csv"}),
    );
    assert_eq!(a.status, 200, "{}", a.body);
    assert!(a.content_type.starts_with("text/csv"));
    assert_eq!(a.body, c.tables[0].1.to_csv());
    let a = run(
        server(),
        &json!({"command": "gait", "segments": 7, "length": 1, "p": 100, "w": 1, "format": "table"}),
    );
    assert_eq!(a.status, 200);
    assert_eq!(a.body, peristalsis::output::table_text(&c.summary));
}

/// 400 with the message and the key.
fn refused(body: &[u8], option: Option<&str>, says: &str) {
    let a = request(server(), "POST", "/api/run", body);
    assert_eq!(a.status, 400, "{}", a.body);
    let v = a.json();
    assert_eq!(
        v["option"].as_str(),
        option,
        "option of {}",
        String::from_utf8_lossy(body)
    );
    let e = v["error"].as_str().unwrap();
    assert!(e.contains(says), "`{e}` does not say `{says}`");
}

#[test]
fn bad_json_and_non_objects_are_400() {
    refused(b"{\"command\": \"gait\", ", None, "not valid JSON");
    refused(b"", None, "not valid JSON");
    refused(b"[1, 2]", None, "must be a JSON object");
    refused(b"\"gait\"", None, "must be a JSON object");
}

#[test]
fn invalid_scenarios_are_400_naming_the_key() {
    let base = json!({"command": "gait", "segments": 15, "length": 1, "p": 100, "w": 1});
    let with = |k: &str, v: Value| {
        let mut s = base.clone();
        s[k] = v;
        s.to_string().into_bytes()
    };
    refused(
        &with("bogus", json!(3)),
        Some("bogus"),
        "unknown field `bogus`",
    );
    refused(
        &with("segments", json!("abc")),
        Some("segments"),
        "invalid type",
    );
    refused(
        &with("segments", json!(1.5)),
        Some("segments"),
        "invalid type",
    );
    refused(&with("p", json!(-1)), Some("p"), "p must be in [0, ∞]");
    refused(&with("length", json!(-1)), Some("length"), "length");
    refused(&with("segments", json!(1)), Some("segments"), "segments");
    refused(&with("a", json!("nope")), Some("a"), "unknown variant");
    refused(
        &with("command", json!("dance")),
        Some("command"),
        "unknown command",
    );
    refused(&with("segments", json!(null)), Some("segments"), "null");
    refused(
        &with("grid", json!({"p": [1, 2]})),
        Some("grid"),
        "peristalsis sweep",
    );
    refused(
        &with("segments", json!(u64::MAX)),
        Some("segments"),
        "too large",
    );
    let missing = json!({"command": "gait", "segments": 15, "length": 1, "p": 100});
    refused(
        missing.to_string().as_bytes(),
        Some("w"),
        "missing field `w`",
    );
    refused(
        b"{\"segments\": 3}",
        Some("command"),
        "missing key `command`",
    );
    // the message is the one `peristalsis run` gives for the same TOML (the keys one a line,
    // in the order of serde_json's map: sorted)
    let a = run(
        server(),
        &json!({"command": "gait", "segments": 15, "length": -1, "p": 100, "w": 1}),
    );
    let src = Source::inline("command = \"gait\"\nlength = -1\np = 100\nsegments = 15\nw = 1\n");
    let lib = Scenario::parse(&src)
        .and_then(|s| s.compute(Some(&src), false))
        .unwrap_err();
    assert_eq!(a.json()["error"].as_str().unwrap(), format!("{lib:#}"));
}

#[test]
fn keys_naming_files_are_refused() {
    for (key, command) in [
        ("gait-csv", "simulate"),
        ("coefficients-json", "load-curve"),
        ("out", "gait"),
    ] {
        let s = json!({"command": command, "length": 1, "p": 100, key: "/etc/passwd"});
        let a = run(server(), &s);
        assert_eq!(a.status, 400, "{}", a.body);
        let v = a.json();
        assert_eq!(v["option"], key);
        assert!(
            v["error"]
                .as_str()
                .unwrap()
                .contains("reads and writes no files")
        );
    }
}

#[test]
fn oversized_bodies_are_413() {
    let pad = "0,".repeat(peristalsis_serve::MAX_BODY_BYTES / 2 + 10);
    let body = format!(
        "{{\"command\": \"simulate\", \"length\": 1, \"p\": 2, \"period\": 1, \"periods\": 1, \"amplitudes\": [{pad}0]}}"
    );
    let a = request(server(), "POST", "/api/run", body.as_bytes());
    assert_eq!(a.status, 413, "{}", a.body);
    assert!(
        a.json()["error"]
            .as_str()
            .unwrap()
            .contains("over the limit")
    );
}

fn capped(scenario: Value, option: &str, cap: u64) {
    let a = run(server(), &scenario);
    assert_eq!(a.status, 422, "{}", a.body);
    let v = a.json();
    assert_eq!(v["option"], option, "{v}");
    assert_eq!(v["cap"], cap, "{v}");
    assert!(v["error"].as_str().unwrap().contains(&cap.to_string()));
}

/// A heterogeneous body is solved densely whatever `solver` says (auto chooses dense for it):
/// the dense solver's cap applies, and a body just under it is computed.
#[test]
fn a_body_obeys_the_dense_cap() {
    let body = |n: u64| {
        json!({"command": "gait", "segments": n, "length": 1, "p": 100, "w": 1,
               "mus": (0..n).map(|i| if i == 0 { 2.0 } else { 1.0 }).collect::<Vec<f64>>()})
    };
    capped(body(1001), "segments", 1000);
    let a = run(server(), &body(6));
    assert_eq!(a.status, 200, "{}", a.body);
    assert_eq!(a.json()["mus"][0], 2.0);
}

#[test]
fn sizes_above_the_interactive_caps_are_422_with_the_cap() {
    let g = |n: u64| json!({"command": "gait", "segments": n, "length": 1, "p": 100, "w": 1});
    capped(g(1_000_001), "segments", 1_000_000);
    let mut dense = g(1001);
    dense["solver"] = json!("dense");
    capped(dense, "segments", 1000);
    let mut band = g(100);
    band["band"] = json!(17);
    capped(band, "band", 16);
    capped(
        json!({"command": "simulate", "segments": 10_001, "length": 1, "p": 100, "amplitude": 0.1,
               "phase-step": 0.5, "period": 1, "periods": 1}),
        "segments",
        10_000,
    );
    capped(
        json!({"command": "simulate", "segments": 10, "length": 1, "p": 100, "amplitude": 0.1,
               "phase-step": 0.5, "period": 1, "periods": 10_001, "format": "csv"}),
        "periods",
        1_000_000,
    );
    capped(
        json!({"command": "wave", "shape": "smooth", "amplitude": 0.6, "speed": 1.5, "length": 1,
               "p": 2, "t-end": 4, "samples": 10_001}),
        "samples",
        10_000,
    );
    capped(
        json!({"command": "fang", "segments": 201, "length": 1, "p": 100, "amplitude": 0.001, "period": 1}),
        "segments",
        200,
    );
    capped(
        json!({"command": "optimize", "segments": 41, "length": 1, "p": 100, "w": 1, "cost": 1, "harmonics": 4}),
        "harmonics",
        160,
    );
    // just under a cap is computed (and is the library's)
    let a = run(
        server(),
        &g(1_000_000)
            .as_object()
            .map(|o| {
                let mut o = o.clone();
                o.insert("summary".into(), json!(true));
                Value::Object(o)
            })
            .unwrap(),
    );
    assert_eq!(a.status, 200, "{}", a.body);
}

#[test]
fn the_caps_are_listed() {
    let a = request(server(), "GET", "/api/caps", b"");
    assert_eq!(a.status, 200);
    let v = a.json();
    assert_eq!(
        v["caps"].as_array().unwrap().len(),
        peristalsis_serve::api::CAPS.len()
    );
    assert_eq!(v["max_body_bytes"], peristalsis_serve::MAX_BODY_BYTES);
}

#[test]
fn concurrent_requests_each_get_their_own_answer() {
    let addr = server();
    let ps = [0.0, 2.0, 3.5, 10.0, 100.0, 1000.0, 0.5, 7.0];
    let handles: Vec<_> = ps
        .iter()
        .map(|&p| {
            std::thread::spawn(move || {
                let s = json!({"command": "gait", "segments": 20, "length": 1, "p": p, "w": 1});
                (p, run(addr, &s))
            })
        })
        .collect();
    for h in handles {
        let (p, a) = h.join().unwrap();
        assert_eq!(a.status, 200, "{}", a.body);
        let toml = format!("command = \"gait\"\nsegments = 20\nlength = 1\np = {p:?}\nw = 1\n");
        assert_eq!(a.body, library(&toml), "p = {p}");
    }
}

#[test]
fn the_time_limit_and_the_bound_on_computations() {
    // one slot, 100 ms: a long gait (the dense solver at N = 1000, ~1 s) outlives the limit (503) and
    // keeps its slot until it ends, so a short one sent meanwhile waits and is also refused
    let addr = start(Limits {
        timeout: Duration::from_millis(100),
        max_concurrent: 1,
    });
    let long = std::thread::spawn(move || {
        run(
            addr,
            &json!({"command": "gait", "segments": 1000, "length": 1, "p": 100, "w": 1, "solver": "dense", "summary": true}),
        )
    });
    std::thread::sleep(Duration::from_millis(50));
    let short = run(
        addr,
        &json!({"command": "gait", "segments": 15, "length": 1, "p": 100, "w": 1}),
    );
    let long = long.join().unwrap();
    assert_eq!(long.status, 503, "{}", long.body);
    assert!(
        long.json()["error"]
            .as_str()
            .unwrap()
            .contains("did not finish")
    );
    assert_eq!(short.status, 503, "{}", short.body);
    assert!(
        short.json()["error"]
            .as_str()
            .unwrap()
            .contains("slots stayed busy")
    );
    // once the slot is free the same short request is answered
    let mut answered = false;
    for _ in 0..100 {
        std::thread::sleep(Duration::from_millis(100));
        let a = run(
            addr,
            &json!({"command": "gait", "segments": 15, "length": 1, "p": 100, "w": 1}),
        );
        if a.status == 200 {
            answered = true;
            break;
        }
    }
    assert!(answered, "the slot was never freed");
}

#[test]
fn the_page_and_its_assets_are_served_without_network_loads() {
    let a = request(server(), "GET", "/", b"");
    assert_eq!(a.status, 200);
    assert!(a.content_type.starts_with("text/html"));
    assert!(a.body.contains("id=\"eigenvalue\""));
    for (name, ctype, body) in peristalsis_serve::assets::ASSETS {
        let a = request(server(), "GET", &format!("/assets/{name}"), b"");
        assert_eq!(a.status, 200);
        assert_eq!(a.content_type, ctype);
        assert_eq!(a.body, body);
        for text in [a.body.as_str(), peristalsis_serve::assets::INDEX] {
            assert!(
                !text.contains("http://") && !text.contains("https://") && !text.contains("//cdn"),
                "{name}: a network address"
            );
        }
    }
    assert_eq!(request(server(), "GET", "/assets/nope.js", b"").status, 404);
}
