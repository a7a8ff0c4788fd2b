//! Issue 19's goal: a round trip of `POST /api/run` for `gait` with N ≤ 1000 under 100 ms on
//! this machine. Measured against the baseline of the same run: the library computing the same
//! scenario in this process (`Scenario::parse` + `compute` + `summary_json`, what the server
//! does behind HTTP), so `api / library` is the cost of HTTP, JSON and the blocking pool.
//!
//! `cargo bench -p peristalsis-serve --bench round_trip`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use peristalsis::output::summary_json;
use peristalsis::scenario::{Scenario, Source};

#[path = "../tests/support/mod.rs"]
mod support;

fn library(toml: &str) -> String {
    let src = Source::inline(toml);
    let s = Scenario::parse(&src).expect("a valid scenario");
    summary_json(&s.compute(Some(&src), false).expect("computes").summary).expect("JSON")
}

fn round_trip(c: &mut Criterion) {
    let addr = support::start(peristalsis_serve::Limits::default());
    let mut g = c.benchmark_group("gait_round_trip");
    g.sample_size(20);
    for n in [15usize, 100, 1000] {
        let body =
            serde_json::json!({"command": "gait", "segments": n, "length": 1, "p": 100, "w": 1});
        let toml = format!("command = \"gait\"\nsegments = {n}\nlength = 1.0\np = 100\nw = 1.0\n");
        // what is timed is a correct answer: the API's bytes are the library's
        let a = support::run(addr, &body);
        assert_eq!(a.status, 200, "{}", a.body);
        assert_eq!(
            a.body,
            library(&toml),
            "N = {n}: the API and the library differ"
        );
        g.bench_with_input(BenchmarkId::new("api", n), &body, |b, body| {
            b.iter(|| support::run(addr, body))
        });
        g.bench_with_input(BenchmarkId::new("library", n), &toml, |b, t| {
            b.iter(|| library(t))
        });
    }
    g.finish();
}

criterion_group!(benches, round_trip);
criterion_main!(benches);
