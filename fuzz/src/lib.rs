//! The harness shared by the fuzz targets (`fuzz_targets/*.rs`, FUZZING.md): each target hands
//! its bytes to one function here, which drives the CLI library the way `peristalsis run`,
//! `peristalsis sweep` and `--gait-csv` do and panics (a finding) when an invariant breaks:
//! no panic anywhere, a successful result's JSON has only finite numbers and round-trips, its
//! tables hold finite numbers, an error has a message. Nothing here writes a file.

use libfuzzer_sys::arbitrary::{Result as ArbResult, Unstructured};
use peristalsis::output::{Computed, check_finite};
use peristalsis::scenario::{Scenario, Source, parse_scenario};
use peristalsis_kinematics::{Interpolation, StrainHistory, Tabulated};
use serde_json::Value;
use std::path::PathBuf;

/// Once per process: single-threaded dense algebra (as the binary sets it) and a one-thread
/// rayon pool (`fang` runs its starts in parallel; the fuzzer runs on one core).
pub fn init() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        faer::set_global_parallelism(faer::Par::Seq);
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build_global();
    });
}

fn source(name: &str, text: &str) -> Source {
    Source {
        path: PathBuf::from(name),
        text: text.to_owned(),
    }
}

/// An error must say something.
fn check_error(e: &peristalsis::Error) {
    let msg = format!("{e:#}");
    assert!(!msg.trim().is_empty(), "an error without a message");
}

/// Size caps of the `scenario` target, so that one execution takes milliseconds: a scenario
/// above a cap is skipped (not clamped, so every input replays unchanged with
/// `peristalsis run`). `scenario_wide` computes within them and only checks above them.
#[derive(Debug, Clone, Copy)]
pub struct Caps {
    pub segments: usize,
    /// `gait` alone (cheap, and its structured solver starts at 27 segments).
    pub gait_segments: usize,
    pub periods: usize,
    pub samples: usize,
    pub coefficients: usize,
    pub starts: usize,
    pub harmonics: usize,
    pub iterations: usize,
    pub band: usize,
    /// Smallest `rtol`/`tolerance` (the work grows as they shrink).
    pub tolerance: f64,
}

/// The caps of the `scenario` target.
pub const SMALL: Caps = Caps {
    segments: 12,
    gait_segments: 32,
    periods: 4,
    samples: 64,
    coefficients: 8,
    starts: 2,
    harmonics: 2,
    iterations: 30,
    band: 4,
    tolerance: 1e-12,
};

/// Scenarios that name files (`out` is written, `gait-csv` and `coefficients-json` are read)
/// are not run: the fuzzer must not touch the file system.
fn names_files(s: &Scenario) -> bool {
    match s {
        Scenario::Wave(a) => a.out.is_some(),
        Scenario::Simulate(a) => a.out.is_some() || a.gait_csv.is_some(),
        Scenario::Gait(a) => a.out.is_some(),
        Scenario::Fang(a) => a.out.is_some(),
        Scenario::Optimize(a) => a.out.is_some(),
        Scenario::LoadCurve(a) => {
            a.out.is_some() || a.gait_csv.is_some() || a.coefficients_json.is_some()
        }
    }
}

fn within(s: &Scenario, c: &Caps) -> bool {
    let tol = |x: f64| !(x < c.tolerance);
    match s {
        Scenario::Wave(a) => {
            a.samples <= c.samples && a.cos.len().max(a.sin.len()) <= c.coefficients
        }
        Scenario::Simulate(a) => {
            a.segments.is_none_or(|n| n <= c.segments)
                && a.periods <= c.periods
                && a.samples_per_period <= c.samples
                && tol(a.rtol)
        }
        Scenario::Gait(a) => {
            a.segments <= c.gait_segments
                && a.field_samples <= c.samples
                && a.band.is_none_or(|k| k <= c.band)
        }
        Scenario::Fang(a) => a.segments <= c.segments && a.starts <= c.starts,
        Scenario::Optimize(a) => {
            a.segments <= c.segments.min(4)
                && a.harmonics <= c.harmonics
                && a.max_iterations <= c.iterations
                && tol(a.tolerance)
        }
        Scenario::LoadCurve(a) => {
            a.segments.is_none_or(|n| n <= c.segments) && a.points <= c.samples
        }
    }
}

/// The invariants of a successful computation.
fn check_computed(c: &Computed) {
    let summary = Value::Object(c.summary.clone());
    if let Err(e) = check_finite(&summary, "summary") {
        panic!("{e}: {summary}");
    }
    let text = serde_json::to_string_pretty(&summary).expect("a summary serialises");
    let back: Value = serde_json::from_str(&text).expect("the summary's JSON parses");
    assert_eq!(back, summary, "the summary's JSON does not round-trip");
    for (name, t) in &c.tables {
        for (i, row) in t.rows.iter().enumerate() {
            assert_eq!(row.len(), t.header.len(), "{name} row {i}: width");
            if let Some(x) = row.iter().find(|x| !x.is_finite()) {
                panic!("{name} row {i}: {x} in {row:?}");
            }
        }
    }
}

/// A TOML scenario through `peristalsis run`'s parsing and validation and, within `caps`
/// (none: any size), its computation.
pub fn scenario(text: &str, caps: Option<&Caps>) {
    init();
    let src = source("fuzz.toml", text);
    let s = match parse_scenario(&src) {
        Ok(s) => s,
        Err(e) => return check_error(&e),
    };
    if names_files(&s) || caps.is_some_and(|c| !within(&s, c)) {
        return;
    }
    match s.compute(Some(&src), true) {
        Ok(c) => check_computed(&c),
        Err(e) => check_error(&e),
    }
}

/// The checks a command makes before any work (the caps of `peristalsis::limits`, options of
/// another shape, the memory estimate), without the work: they must accept or refuse quickly
/// at any size, which libFuzzer's `-timeout` checks.
fn validate(s: &Scenario, src: &Source) {
    use peristalsis::{fang, gait, load_curve, optimize, simulate, wave};
    let src = Some(src);
    let need = match s {
        Scenario::Wave(a) => wave::needs(a, src),
        Scenario::Simulate(a) => simulate::needs(a, src, true),
        Scenario::Gait(a) => gait::needs(a, src, true),
        Scenario::Fang(a) => fang::needs(a, src),
        Scenario::Optimize(a) => optimize::needs(a, src),
        Scenario::LoadCurve(a) => load_curve::needs(a, src),
    };
    if let Err(e) = need.and_then(|n| n.check()) {
        check_error(&e)
    }
}

/// `scenario_wide`'s path: a scenario within `caps` is computed as by [`scenario`]; above
/// them only its checks run ([`validate`]). A size the library accepts may legitimately take
/// minutes (its caps are set for a user's patience, e.g. 10⁶ wave samples, about 5 minutes),
/// which is not a finding, so the fuzzer computes only what fits its own time budget.
pub fn scenario_checked(text: &str, caps: &Caps) {
    init();
    let src = source("fuzz.toml", text);
    let s = match parse_scenario(&src) {
        Ok(s) => s,
        Err(e) => return check_error(&e),
    };
    if names_files(&s) {
        return;
    }
    if !within(&s, caps) {
        return validate(&s, &src);
    }
    match s.compute(Some(&src), true) {
        Ok(c) => check_computed(&c),
        Err(e) => check_error(&e),
    }
}

/// Seed scenarios of `scenario_wide` (the shipped configs, minus files and output keys).
const BASES: &[&str] = &[
    include_str!("../../configs/fig4/smooth_p2.toml"),
    include_str!("../../configs/fig4/smooth_pinf.toml"),
    include_str!("../../configs/fig5/square_p10.toml"),
    "command = \"wave\"\nshape = \"fourier\"\nmean = 0.0\ncos = [0.3, 0.1]\nsin = [0.0, 0.05]\nspeed = 1.0\nlength = 1.0\np = 10\nt-end = 2.0\n",
    include_str!("../../configs/peristalsis_n50.toml"),
    "command = \"simulate\"\nsegments = 6\nlength = 1.0\np = \"inf\"\namplitude = 0.3\nphase-step = 1.0\nperiod = 1.0\nperiods = 3\n",
    include_str!("../../configs/fig6_gait_n15.toml"),
    include_str!("../../configs/fig9_periodic.toml"),
    "command = \"gait\"\nsegments = 40\nlength = 1.0\np = 100\nw = 1.0\nband = 3\nsummary = true\n",
    "command = \"gait\"\nsegments = 10\nlength = 1.0\np = 10\nw = 1.0\na = \"identity\"\nb = \"dissipation\"\n",
    include_str!("../../configs/fang_n25.toml"),
    include_str!("../../configs/optimize_n10.toml"),
    include_str!("../../configs/load_curve.toml"),
];

/// The integer options that set a size (work or memory), per command.
fn size_keys(command: &str) -> &'static [&'static str] {
    match command {
        "wave" => &["samples"],
        "simulate" => &["segments", "periods", "samples-per-period"],
        "gait" => &["segments", "band", "field-samples"],
        "fang" => &["segments", "starts"],
        "optimize" => &["segments", "harmonics", "max-iterations"],
        "load-curve" => &["segments", "points"],
        _ => &[],
    }
}

/// The real options whose magnitude sets the work (tolerances, time spans, the exponent).
fn scale_keys(command: &str) -> &'static [&'static str] {
    match command {
        "wave" => &["t-end", "p", "speed", "length"],
        "simulate" => &["rtol", "p", "period", "length"],
        "gait" => &["p", "w", "length"],
        "fang" => &["p", "length"],
        "optimize" => &["tolerance", "p", "cost", "w"],
        "load-curve" => &["p", "force-min", "force-max"],
        _ => &[],
    }
}

/// An integer a user can type for a count: 0..=i64::MAX, log-uniform (every bit length as
/// likely), with the edges 0, 1, 2 and the largest TOML integer drawn often.
fn typable_count(u: &mut Unstructured) -> ArbResult<i64> {
    Ok(match u.int_in_range(0u8..=7)? {
        0 => 0,
        1 => 1,
        2 => 2,
        3 => i64::MAX,
        _ => {
            let bits = u.int_in_range(1u32..=63)?;
            let low: u64 = u.arbitrary()?;
            let top = 1u64 << (bits - 1);
            (top | (low & (top - 1))) as i64
        }
    })
}

/// A real of any sign and magnitude a user can type (1e-308..1e308, zero, inf).
fn typable_real(u: &mut Unstructured) -> ArbResult<toml::Value> {
    Ok(match u.int_in_range(0u8..=9)? {
        0 => toml::Value::Float(0.0),
        1 => toml::Value::Float(f64::INFINITY),
        2 => toml::Value::String("inf".into()),
        _ => {
            let e = u.int_in_range(-308i32..=308)?;
            let m = 1.0 + u.int_in_range(0u32..=999)? as f64 / 1000.0;
            let sign = if u.ratio(1u8, 4u8)? { -1.0 } else { 1.0 };
            toml::Value::Float(sign * m * 10f64.powi(e))
        }
    })
}

/// `scenario_wide`: a shipped scenario with its size options (and some scale options) redrawn
/// from the whole range a user can type. Within the `scenario` target's caps it is computed;
/// above them the command's checks run alone ([`scenario_checked`]): a slow check is a finding
/// through libFuzzer's `-timeout`, a large allocation through `-rss_limit_mb`.
///
/// With `PERISTALSIS_FUZZ_PRINT=1` in the environment the scenario text is printed to stderr
/// first (to turn a finding into a file for `peristalsis run`), and with `=only` not run.
pub fn scenario_wide(data: &[u8]) {
    static PRINT: std::sync::OnceLock<Option<String>> = std::sync::OnceLock::new();
    let print = PRINT.get_or_init(|| std::env::var("PERISTALSIS_FUZZ_PRINT").ok());
    let mut u = Unstructured::new(data);
    let Ok(text) = wide_text(&mut u) else { return };
    if let Some(mode) = print {
        eprintln!("--- scenario ---\n{text}--- end ---");
        if mode == "only" {
            return;
        }
    }
    scenario_checked(&text, &SMALL);
}

/// The scenario text `scenario_wide` runs for `data` (also for replaying a finding).
pub fn wide_text(u: &mut Unstructured) -> ArbResult<String> {
    let base = *u.choose(BASES)?;
    let mut t: toml::Table = toml::from_str(base).expect("the bases parse");
    t.remove("format");
    t.remove("out");
    let command = t["command"].as_str().expect("command").to_owned();
    for key in size_keys(&command) {
        if u.arbitrary::<bool>()? {
            t.insert((*key).into(), toml::Value::Integer(typable_count(u)?));
        }
    }
    for key in scale_keys(&command) {
        if u.ratio(1u8, 3u8)? {
            t.insert((*key).into(), typable_real(u)?);
        }
    }
    if command == "wave" && t.get("shape").and_then(|s| s.as_str()) == Some("fourier") {
        // the number of Fourier coefficients: up to 2^16 typed numbers
        if u.arbitrary::<bool>()? {
            let k = 1usize << u.int_in_range(0u32..=16)?;
            let c = toml::Value::Array(vec![toml::Value::Float(0.3 / k as f64); k]);
            t.insert("cos".into(), c.clone());
            t.insert("sin".into(), c);
        }
    }
    Ok(toml::to_string(&t).expect("a table serialises"))
}

/// The most grid points the `sweep` target lets a plan have (the CLI allows
/// `peristalsis::sweep::MAX_POINTS`): every point is expanded, and checked below when the
/// grid is small, so a bigger grid would only make an execution slow.
pub const SWEEP_POINTS: usize = 4096;

/// A sweep file through `peristalsis sweep`'s parsing and checks and its grid expansion,
/// without running a point: an accepted plan has the points its axes say, every point (all of
/// them up to 256, else three) has every axis and parses as a scenario of the command, and the
/// fingerprint is stable.
pub fn sweep(text: &str) {
    init();
    let plan = match peristalsis::sweep::plan(source("fuzz-sweep.toml", text), SWEEP_POINTS) {
        Ok(p) => p,
        Err(e) => return check_error(&e),
    };
    let axes = plan.axes();
    let n = plan.points();
    let product = axes.iter().map(|a| a.1).product::<usize>();
    assert!(
        n >= 1 && n == product && n <= SWEEP_POINTS,
        "{n} points for axes {axes:?}"
    );
    let command: toml::Table = toml::from_str(text).expect("an accepted sweep is TOML");
    let command = command["command"].clone();
    let samples: Vec<usize> = if n <= 256 {
        (0..n).collect()
    } else {
        vec![0, n / 2, n - 1]
    };
    for i in samples {
        let mut point = plan.point(i);
        for (name, _) in &axes {
            assert!(point.contains_key(*name), "point {i} lacks axis {name}");
        }
        point.insert("command".into(), command.clone());
        let text = toml::to_string(&point).expect("a point serialises as TOML");
        if let Err(e) = parse_scenario(&source("point.toml", &text)) {
            panic!("point {i} was accepted by the plan but does not parse: {e:#}\n{text}");
        }
    }
    let again = peristalsis::sweep::plan(source("fuzz-sweep.toml", text), SWEEP_POINTS)
        .expect("a sweep that parsed once parses again");
    assert_eq!(
        again.fingerprint(),
        plan.fingerprint(),
        "fingerprint not stable"
    );
}

/// A strain log through `--gait-csv`'s reader and the tabulated history with both
/// interpolations: minima and values finite, the linear interpolant through the samples.
pub fn strain_csv(data: &[u8]) {
    let log = match peristalsis::gait_csv::parse(data, "fuzz.csv".as_ref()) {
        Ok(l) => l,
        Err(e) => return check_error(&e),
    };
    assert!(!log.rows.is_empty());
    assert_eq!(log.times.len(), log.rows.len());
    assert_eq!(log.lines.len(), log.rows.len());
    let n = log.rows[0].len();
    assert!(n >= 1);
    assert!(log.rows.iter().all(|r| r.len() == n));
    assert!(
        log.times
            .iter()
            .chain(log.rows.iter().flatten())
            .all(|x| x.is_finite())
    );
    let m = log.times.len();
    let span = log.times[m - 1] - log.times[0];
    // the period as a log is used: one spacing past the last row, and the closing-row form
    let mut periods = vec![if m > 1 {
        span * m as f64 / (m - 1) as f64
    } else {
        1.0
    }];
    if span > 0.0 {
        periods.push(span);
    }
    for period in periods {
        for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
            if let Ok(tab) = Tabulated::new(log.times.clone(), log.rows.clone(), period, interp) {
                check_table(&tab, &log.times, &log.rows, interp);
            }
        }
    }
}

fn check_table(tab: &Tabulated, times: &[f64], rows: &[Vec<f64>], interp: Interpolation) {
    let n = tab.segments();
    let period = tab.period();
    let minima = tab.minima();
    assert_eq!(minima.len(), n);
    for (k, m) in minima.iter().enumerate() {
        assert!(m.value.is_finite(), "segment {k}: minimum {m:?}");
        assert!(
            (0.0..period).contains(&m.time),
            "segment {k}: {m:?}, T = {period}"
        );
        let lowest = rows.iter().map(|r| r[k]).fold(f64::INFINITY, f64::min);
        // (a closing row at t0 + T may sit 1e-12 below the first row it repeats)
        assert!(
            m.value <= lowest + 1e-12 * (1.0 + lowest.abs()),
            "segment {k}: minimum {} above a sample {lowest}",
            m.value
        );
    }
    let mut strain = vec![0.0; n];
    let mut rate = vec![0.0; n];
    let t0 = times[0];
    let mut at = |t: f64| -> Vec<f64> {
        // a query time the harness makes from a period near f64::MAX can overflow (t0 − 7.5·T);
        // a time that is not a number is not a question (no caller forms one: simulated times
        // are checked finite up front), so only finite times are asked
        if !t.is_finite() {
            return Vec::new();
        }
        tab.eval(t, &mut strain, &mut rate);
        for k in 0..n {
            assert!(
                strain[k].is_finite() && rate[k].is_finite(),
                "t = {t}: segment {k}: strain {}, rate {}",
                strain[k],
                rate[k]
            );
        }
        // the minima are those of the interpolant: no value below them
        for (k, m) in minima.iter().enumerate() {
            assert!(
                strain[k] >= m.value - 1e-9 * (1.0 + strain[k].abs()),
                "t = {t}: segment {k}: {} below the minimum {m:?}",
                strain[k]
            );
        }
        strain.clone()
    };
    for j in 0..times.len().min(64) {
        let s = at(times[j]);
        if interp == Interpolation::Linear && times[j] - t0 < period {
            for k in 0..n {
                let y = rows[j][k];
                assert!(
                    (s[k] - y).abs() <= 1e-12 * y.abs().max(1.0),
                    "t = {}: segment {k}: {} for the sample {y}",
                    times[j],
                    s[k]
                );
            }
        }
    }
    for i in 0..8 {
        at(t0 + period * i as f64 / 7.0);
        at(t0 - period * (i as f64 + 0.5));
    }
    // between the first samples, where a spline overshoots
    for j in 0..times.len().min(16) - 1 {
        for f in [0.25, 0.5, 0.75] {
            at(times[j] + f * (times[j + 1] - times[j]));
        }
    }
}
