//! One point of a sweep: its options, typed — the fixed part of the file parsed once, then the
//! axis values set field by field (each a numeric option, parsed by its field's own type, as
//! the whole file would parse it) — the command's computation of the outputs wanted, and its
//! summary flattened into the point's text cells (`ipd.rho` for nested keys).

use super::checkpoint::Cells;
use super::command::Command;
use crate::args::{FangArgs, GaitArgs, LoadCurveArgs, OptimizeArgs, SimulateArgs, WaveArgs};
use crate::limits::Need;
use crate::output::fmt_num;
use crate::scenario::Source;
use crate::want::Want;
use crate::{Error, Result};
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use std::sync::Arc;

/// The typed options of a point.
#[derive(Debug, Clone)]
pub(super) enum Options {
    Gait(GaitArgs),
    Simulate(SimulateArgs),
    Wave(WaveArgs),
    Fang(FangArgs),
    Optimize(OptimizeArgs),
    LoadCurve(LoadCurveArgs),
}

/// A numeric option's value, parsed by the type of its field.
fn field<T: DeserializeOwned>(v: &toml::Value) -> Result<T, String> {
    T::deserialize(v.clone()).map_err(|e| e.message().trim().to_string())
}

/// A list of `n` values from `list` (one value or `n`) or, when it is empty, `scalar` (taken:
/// the scalar and the list are exclusive).
fn fill<T: Clone>(
    list: &mut Vec<T>,
    scalar: Option<T>,
    n: usize,
    name: &str,
) -> Result<(), String> {
    match list.len() {
        0 => match scalar {
            Some(x) => *list = vec![x; n],
            None => return Err(format!("`{name}` needs the other segments' values")),
        },
        1 => *list = vec![list[0].clone(); n],
        m if m != n => return Err(format!("`{name}` has {m} values, segments is {n}")),
        _ => {}
    }
    Ok(())
}

/// Sets segment K of `lengths`, `mus` or `ps` (`key` = `LIST.K`, module `indexed`).
fn set_segment(
    n: Option<usize>,
    key: &str,
    v: &toml::Value,
    (length, lengths): (&mut Option<f64>, &mut Vec<f64>),
    (mu, mus): (f64, &mut Vec<f64>),
    (p, ps): (
        &mut Option<crate::args::PValue>,
        &mut Vec<crate::args::PValue>,
    ),
) -> Result<(), String> {
    let (base, index) = key.split_once('.').ok_or_else(|| not_numeric(key))?;
    let k: usize = index.parse().map_err(|_| not_numeric(key))?;
    let n = n.ok_or_else(|| format!("`{key}` needs the number of segments"))?;
    if k == 0 || k > n {
        return Err(format!(
            "`{key}`: segment {k} is not a segment of this body: segments are numbered 1 to {n}"
        ));
    }
    match base {
        "lengths" => {
            let scalar = if lengths.is_empty() {
                length.take()
            } else {
                None
            };
            fill(lengths, scalar, n, base)?;
            lengths[k - 1] = field(v)?;
        }
        "mus" => {
            fill(mus, Some(mu), n, base)?;
            mus[k - 1] = field(v)?;
        }
        "ps" => {
            let scalar = if ps.is_empty() { p.take() } else { None };
            fill(ps, scalar, n, base)?;
            ps[k - 1] = field(v)?;
        }
        _ => return Err(not_numeric(key)),
    }
    Ok(())
}

impl Options {
    /// The options of `command` from a whole table (the fixed keys and one value per axis).
    pub(super) fn parse(command: Command, t: &toml::Table) -> Result<Options> {
        let v = toml::Value::Table(t.clone());
        Ok(match command {
            Command::Gait => Self::Gait(v.try_into().map_err(Error::sweep)?),
            Command::Simulate => Self::Simulate(v.try_into().map_err(Error::sweep)?),
            Command::Wave => Self::Wave(v.try_into().map_err(Error::sweep)?),
            Command::Fang => Self::Fang(v.try_into().map_err(Error::sweep)?),
            Command::Optimize => Self::Optimize(v.try_into().map_err(Error::sweep)?),
            Command::LoadCurve => Self::LoadCurve(v.try_into().map_err(Error::sweep)?),
        })
    }

    /// Sets the numeric option `key` (a name of `Command::numeric`) to `v`; the message of
    /// the field's parse on failure.
    pub(super) fn set(&mut self, key: &str, v: &toml::Value) -> Result<(), String> {
        if key.contains('.') {
            return match self {
                Self::Gait(a) => set_segment(
                    Some(a.segments),
                    key,
                    v,
                    (&mut a.length, &mut a.lengths),
                    (1.0, &mut a.mus),
                    (&mut a.p, &mut a.ps),
                ),
                Self::Simulate(a) => {
                    let n = a
                        .segments
                        .or((!a.amplitudes.is_empty()).then_some(a.amplitudes.len()));
                    set_segment(
                        n,
                        key,
                        v,
                        (&mut a.length, &mut a.lengths),
                        (a.mu, &mut a.mus),
                        (&mut a.p, &mut a.ps),
                    )
                }
                Self::Optimize(a) => set_segment(
                    Some(a.segments),
                    key,
                    v,
                    (&mut a.length, &mut a.lengths),
                    (a.mu, &mut a.mus),
                    (&mut a.p, &mut a.ps),
                ),
                Self::LoadCurve(a) => set_segment(
                    a.segments,
                    key,
                    v,
                    (&mut a.length, &mut a.lengths),
                    (a.mu, &mut a.mus),
                    (&mut a.p, &mut a.ps),
                ),
                _ => Err(not_numeric(key)),
            };
        }
        match self {
            Self::Gait(a) => match key {
                "segments" => a.segments = field(v)?,
                "length" => a.length = field(v)?,
                "p" => a.p = field(v)?,
                "w" => a.w = field(v)?,
                "period" => a.period = field(v)?,
                "cost" => a.cost = field(v)?,
                _ => return Err(not_numeric(key)),
            },
            Self::Simulate(a) => match key {
                "segments" => a.segments = field(v)?,
                "length" => a.length = field(v)?,
                "p" => a.p = field(v)?,
                "amplitude" => a.amplitude = field(v)?,
                "phase-step" => a.phase_step = field(v)?,
                "period" => a.period = field(v)?,
                "periods" => a.periods = field(v)?,
                "force" => a.force = field(v)?,
                "mu" => a.mu = field(v)?,
                "rtol" => a.rtol = field(v)?,
                _ => return Err(not_numeric(key)),
            },
            Self::Wave(a) => match key {
                "amplitude" => a.amplitude = field(v)?,
                "speed" => a.speed = field(v)?,
                "length" => a.length = field(v)?,
                "wavelength" => a.wavelength = field(v)?,
                "p" => a.p = field(v)?,
                "xi" => a.xi = field(v)?,
                "mean" => a.mean = field(v)?,
                "mu" => a.mu = field(v)?,
                "force" => a.force = field(v)?,
                "t-end" => a.t_end = field(v)?,
                _ => return Err(not_numeric(key)),
            },
            Self::Fang(a) => match key {
                "segments" => a.segments = field(v)?,
                "length" => a.length = field(v)?,
                "p" => a.p = field(v)?,
                "amplitude" => a.amplitude = field(v)?,
                "period" => a.period = field(v)?,
                "starts" => a.starts = field(v)?,
                "seed" => a.seed = field(v)?,
                _ => return Err(not_numeric(key)),
            },
            Self::Optimize(a) => match key {
                "segments" => a.segments = field(v)?,
                "length" => a.length = field(v)?,
                "p" => a.p = field(v)?,
                "w" => a.w = field(v)?,
                "cost" => a.cost = field(v)?,
                "harmonics" => a.harmonics = field(v)?,
                "period" => a.period = field(v)?,
                "force" => a.force = field(v)?,
                "mu" => a.mu = field(v)?,
                "margin" => a.margin = field(v)?,
                "tolerance" => a.tolerance = field(v)?,
                "max-iterations" => a.max_iterations = field(v)?,
                _ => return Err(not_numeric(key)),
            },
            Self::LoadCurve(a) => match key {
                "segments" => a.segments = field(v)?,
                "length" => a.length = field(v)?,
                "p" => a.p = field(v)?,
                "amplitude" => a.amplitude = field(v)?,
                "phase-step" => a.phase_step = field(v)?,
                "period" => a.period = field(v)?,
                "mu" => a.mu = field(v)?,
                "force-min" => a.force_min = field(v)?,
                "force-max" => a.force_max = field(v)?,
                "points" => a.points = field(v)?,
                _ => return Err(not_numeric(key)),
            },
        }
        Ok(())
    }

    /// The command's checks that need no computation (options that do not apply, caps on the
    /// work) and its memory estimate, without computing.
    pub(super) fn needs(&self, src: &Source) -> Result<Need> {
        let src = Some(src);
        match self {
            Self::Gait(a) => crate::gait::needs(a, src, false),
            Self::Simulate(a) => crate::simulate::needs(a, src, false),
            Self::Wave(a) => crate::wave::needs(a, src),
            Self::Fang(a) => crate::fang::needs(a, src),
            Self::Optimize(a) => crate::optimize::needs(a, src),
            Self::LoadCurve(a) => crate::load_curve::needs(a, src),
        }
    }

    /// The command's summary at these options, of the outputs `want` names: `gait`,
    /// `simulate`, `fang` and `load-curve` skip the parts nobody reads (their `compute_for`
    /// says which); `wave` and `optimize` have no part to skip (every output comes from the one
    /// solve).
    fn summary(&self, src: &Source, want: &Want) -> Result<Map<String, Value>> {
        let src = Some(src);
        Ok(match self {
            Self::Gait(a) => crate::gait::compute_for(a, src, false, want)?.summary,
            Self::Simulate(a) => crate::simulate::compute_for(a, src, false, want)?.summary,
            Self::Wave(a) => crate::wave::compute(a, src, false)?.summary,
            Self::Fang(a) => crate::fang::compute_for(a, src, false, want)?.summary,
            Self::Optimize(a) => crate::optimize::compute(a, src, false)?.summary,
            Self::LoadCurve(a) => crate::load_curve::compute_for(a, src, false, want)?.summary,
        })
    }

    /// Runs the computation at these options: its scalar outputs as text, all of them or, when
    /// `want` names some, those — `columns`, the same names shared. A non-finite number among
    /// the outputs written fails the point.
    pub(super) fn cells(&self, src: &Source, want: &Want, columns: &[Arc<str>]) -> Result<Cells> {
        let summary = Value::Object(self.summary(src, want)?);
        let mut cells = Vec::new();
        if want.everything() {
            crate::output::check_finite(&summary, "summary")?;
            flatten("", &summary, &mut cells);
        } else {
            for name in columns {
                match lookup(&summary, name) {
                    Some(Value::Null) => {
                        return Err(Error::numerical(format!(
                            "numerical failure: summary.{name} is not a finite number"
                        )));
                    }
                    Some(v) => {
                        if let Some(text) = scalar(v) {
                            cells.push((name.clone(), text));
                        }
                    }
                    None => {}
                }
            }
        }
        Ok(Cells::new(cells))
    }
}

fn not_numeric(key: &str) -> String {
    format!("`{key}` is not a numeric option")
}

/// The value at the flattened name `name` (`ipd.rho`) of a summary.
fn lookup<'a>(summary: &'a Value, name: &str) -> Option<&'a Value> {
    if let Some(v) = summary.get(name) {
        return Some(v);
    }
    let (head, rest) = name.split_once('.')?;
    lookup(summary.get(head)?, rest)
}

/// A scalar as its CSV cell; `None` for arrays, objects and null.
fn scalar(v: &Value) -> Option<String> {
    match v {
        Value::Number(n) => Some(match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(u)) => u.to_string(),
            _ => fmt_num(n.as_f64().unwrap_or(f64::NAN)),
        }),
        Value::String(s) => Some(s.clone()),
        Value::Bool(b) => Some(b.to_string()),
        Value::Array(_) | Value::Object(_) | Value::Null => None,
    }
}

/// Scalars of a summary as CSV cells (`ipd.rho` for nested objects; arrays are left out: they
/// are per-segment data, which `peristalsis gait --out` writes for one point).
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(Arc<str>, String)>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        other => {
            if let Some(text) = scalar(other) {
                out.push((Arc::from(prefix), text));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::src;
    use std::collections::BTreeMap;

    /// The cells of `o` (options of the scenario `text`) as a map: every output, or `some`.
    fn cells_of(o: &Options, text: &str, some: Option<&[&str]>) -> BTreeMap<String, String> {
        let (want, columns) = match some {
            None => (Want::all(), vec![]),
            Some(s) => (
                Want::only(s.iter().map(|x| x.to_string()).collect()),
                s.iter().map(|x| Arc::from(*x)).collect(),
            ),
        };
        o.cells(&src(text), &want, &columns).unwrap().to_map()
    }

    const BASES: [(Command, &str); 8] = [
        (
            Command::Gait,
            "segments = 6\nlength = 1.0\np = 3\nw = 1.0\n",
        ),
        (
            Command::Gait,
            "segments = 8\nlength = 1.0\np = 3\nw = 1.0\nperiodic = true\n",
        ),
        (
            Command::Gait,
            "segments = 8\nlength = 1.0\np = 3\nw = 1.0\nband = 2\n",
        ),
        (
            Command::Simulate,
            "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nphase-step = 0.5\nperiod = 1.0\nperiods = 1\n",
        ),
        (
            Command::Wave,
            "shape = \"square\"\namplitude = 0.5\nxi = 0.5\nspeed = 1.0\nlength = 1.0\np = 3\nt-end = 1.0\n",
        ),
        (
            Command::Fang,
            "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nperiod = 1.0\nstarts = 2\n",
        ),
        (
            Command::Optimize,
            "segments = 4\nlength = 1.0\np = 3\nw = 1.0\ncost = 0.1\nharmonics = 2\nforce = -0.001\n",
        ),
        (
            Command::LoadCurve,
            "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nphase-step = 0.5\nperiod = 1.0\n",
        ),
    ];

    /// `[sweep] heatmap` and `[sweep] outputs` are checked against `Command::outputs` and
    /// `Command::scalars` before a sweep runs: every output of each command must be listed.
    #[test]
    fn every_output_is_listed() {
        for (cmd, base) in BASES {
            let t: toml::Table = toml::from_str(base).unwrap();
            let cells = cells_of(&Options::parse(cmd, &t).unwrap(), base, None);
            let (numeric, text): (Vec<&String>, Vec<&String>) = cells
                .keys()
                .filter(|k| *k != "command")
                .partition(|k| cells[*k].parse::<f64>().is_ok());
            assert!(numeric.len() >= 10, "{}: {numeric:?}", cmd.name());
            let listed = cmd.outputs(&t);
            for k in numeric {
                assert!(
                    listed.contains(&k.as_str()),
                    "{}: `{k}` is not listed",
                    cmd.name()
                );
            }
            for k in text {
                assert!(
                    cmd.text_outputs().contains(&k.as_str()),
                    "{}: text output `{k}` is not listed",
                    cmd.name()
                );
            }
            assert!(listed.contains(&cmd.default_heatmap(&t)), "{}", cmd.name());
        }
    }

    /// Setting a numeric option on the parsed options gives what parsing the whole table with
    /// that value gives (the same options, or an error both ways), for every numeric option of
    /// every command and values of each kind.
    #[test]
    fn setting_an_option_is_parsing_it() {
        let values = [
            toml::Value::Integer(3),
            toml::Value::Integer(-2),
            toml::Value::Float(0.25),
            toml::Value::Float(-1.5),
            toml::Value::Float(f64::INFINITY),
            toml::Value::String("inf".into()),
        ];
        let mut compared = 0;
        for (cmd, base) in BASES {
            let t: toml::Table = toml::from_str(base).unwrap();
            let parsed = Options::parse(cmd, &t).unwrap();
            for key in cmd.numeric() {
                for v in &values {
                    let mut whole = t.clone();
                    whole.insert(key.to_string(), v.clone());
                    let whole = Options::parse(cmd, &whole).map(|o| format!("{o:?}"));
                    let mut set = parsed.clone();
                    let set = set.set(key, v).map(|()| format!("{set:?}"));
                    match (&whole, &set) {
                        (Ok(a), Ok(b)) => assert_eq!(a, b, "{}: {key} = {v}", cmd.name()),
                        (Err(_), Err(_)) => {}
                        _ => panic!("{}: {key} = {v}: {whole:?} vs {set:?}", cmd.name()),
                    }
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 6 * (6 * 3 + 10 + 10 + 7 + 12 + 10));
    }

    /// The cells of a selection are the same cells of the whole summary, bit for bit.
    #[test]
    fn selected_cells_are_the_whole_summary_s() {
        for (cmd, base) in BASES {
            let t: toml::Table = toml::from_str(base).unwrap();
            let o = Options::parse(cmd, &t).unwrap();
            let all = cells_of(&o, base, None);
            let some: Vec<String> = all.keys().step_by(3).cloned().collect();
            let names: Vec<&str> = some.iter().map(String::as_str).collect();
            let got = cells_of(&o, base, Some(&names));
            let expected: BTreeMap<String, String> =
                all.into_iter().filter(|(k, _)| some.contains(k)).collect();
            assert_eq!(got, expected, "{}", cmd.name());
        }
    }

    /// Each output asked for alone has the bits of the whole summary's, for every command
    /// (the selections that skip a part of the work included).
    #[test]
    fn every_output_alone_is_the_whole_summary_s() {
        for (cmd, base) in BASES {
            let t: toml::Table = toml::from_str(base).unwrap();
            let o = Options::parse(cmd, &t).unwrap();
            let all = cells_of(&o, base, None);
            for (k, v) in &all {
                let got = cells_of(&o, base, Some(&[k.as_str()]));
                assert_eq!(got.len(), 1, "{}: {k}: {got:?}", cmd.name());
                assert_eq!(&got[k], v, "{}: {k}", cmd.name());
            }
        }
    }

    /// Skipping really skips for `simulate`, `load-curve` and `fang`: the integration, the
    /// quadratures and the multi-start run only for the outputs that need them (counted where
    /// they run, on this thread).
    #[test]
    fn other_commands_skip_what_nobody_reads() {
        use crate::fang::counters::{EIGEN_SPEEDS, MULTISTARTS, QUADRATURE_CHECKS};
        use crate::load_curve::counters::LINEARITY_CHECKS;
        use crate::simulate::counters::{INTEGRATIONS, QUADRATURES};
        type Counter = &'static std::thread::LocalKey<std::cell::Cell<usize>>;
        let count = |c: Counter| c.with(|c| c.get());
        // how many times each counter runs for the selection `some` of command `i` of BASES
        let runs = |i: usize, some: Option<&[&str]>, counters: &[Counter]| -> Vec<usize> {
            let (cmd, base) = BASES[i];
            let t: toml::Table = toml::from_str(base).unwrap();
            let o = Options::parse(cmd, &t).unwrap();
            let before: Vec<usize> = counters.iter().map(|c| count(c)).collect();
            cells_of(&o, base, some);
            counters
                .iter()
                .zip(before)
                .map(|(c, b)| count(c) - b)
                .collect()
        };
        let sim = [&INTEGRATIONS, &QUADRATURES];
        assert_eq!(runs(3, None, &sim), [1, 1]);
        assert_eq!(runs(3, Some(&["displacement_per_period"]), &sim), [1, 0]);
        assert_eq!(
            runs(3, Some(&["quadrature_displacement_per_period"]), &sim),
            [0, 1]
        );
        assert_eq!(runs(3, Some(&["direction"]), &sim), [1, 1]);
        assert_eq!(runs(3, Some(&["segments"]), &sim), [0, 0]);

        let lc = [&LINEARITY_CHECKS];
        assert_eq!(runs(7, None, &lc), [1]);
        assert_eq!(runs(7, Some(&["stall_force", "compliance"]), &lc), [0]);
        assert_eq!(runs(7, Some(&["linearity_check"]), &lc), [1]);

        let fang = [&MULTISTARTS, &QUADRATURE_CHECKS, &EIGEN_SPEEDS];
        assert_eq!(runs(5, None, &fang), [1, 1, 1]);
        assert_eq!(
            runs(5, Some(&["eigenvalue", "eigen_linear_speed"]), &fang),
            [0, 0, 0]
        );
        assert_eq!(runs(5, Some(&["eigen_speed"]), &fang), [0, 0, 1]);
        assert_eq!(runs(5, Some(&["fang_speed"]), &fang), [1, 0, 0]);
        assert_eq!(runs(5, Some(&["gain"]), &fang), [1, 0, 1]);
        assert_eq!(runs(5, Some(&["quadrature_check"]), &fang), [1, 1, 0]);
    }

    /// Skipping really skips: on this thread, the parts of `gait` nobody reads are not run
    /// (counted where they run), and what is read has the bits of the whole computation.
    #[test]
    fn outputs_nobody_reads_are_not_computed() {
        use crate::gait::counters::{
            BANDS, CLOSED_FORM_WAVENUMBERS, NONLINEAR_CHECKS, PERIODIC_GAITS,
        };
        let count = |c: &'static std::thread::LocalKey<std::cell::Cell<usize>>| c.with(|c| c.get());
        let finite = "segments = 12\nlength = 1.0\np = 5\nw = 0.5\nband = 2\n";
        let t: toml::Table = toml::from_str(finite).unwrap();
        let o = Options::parse(Command::Gait, &t).unwrap();
        let (n0, b0) = (count(&NONLINEAR_CHECKS), count(&BANDS));
        let all = cells_of(&o, finite, None);
        assert_eq!((count(&NONLINEAR_CHECKS), count(&BANDS)), (n0 + 1, b0 + 1));
        assert!(all.contains_key("nonlinear_displacement_per_period"));
        let some = cells_of(&o, finite, Some(&["eigenvalue", "ipd.rho"]));
        assert_eq!((count(&NONLINEAR_CHECKS), count(&BANDS)), (n0 + 1, b0 + 1));
        assert_eq!(some.len(), 2);
        assert_eq!(some["eigenvalue"], all["eigenvalue"]);
        assert_eq!(some["ipd.rho"], all["ipd.rho"]);
        // the band alone runs the band, not the nonlinear check
        let band = cells_of(&o, finite, Some(&["band.gap_after"]));
        assert_eq!((count(&NONLINEAR_CHECKS), count(&BANDS)), (n0 + 1, b0 + 2));
        assert_eq!(band["band.gap_after"], all["band.gap_after"]);

        // the periodic wavenumber alone: the closed form, no gait
        let periodic = "segments = 40\nlength = 1.0\np = 100\nw = 0.3\nperiodic = true\n";
        let t: toml::Table = toml::from_str(periodic).unwrap();
        let o = Options::parse(Command::Gait, &t).unwrap();
        let (g0, c0) = (count(&PERIODIC_GAITS), count(&CLOSED_FORM_WAVENUMBERS));
        let all = cells_of(&o, periodic, None);
        assert_eq!(
            (count(&PERIODIC_GAITS), count(&CLOSED_FORM_WAVENUMBERS)),
            (g0 + 1, c0)
        );
        let some = cells_of(&o, periodic, Some(&["wavenumber", "wavenumber_formula"]));
        assert_eq!(
            (count(&PERIODIC_GAITS), count(&CLOSED_FORM_WAVENUMBERS)),
            (g0 + 1, c0 + 1)
        );
        assert_eq!(some["wavenumber"], all["wavenumber"]);
        assert_eq!(some["wavenumber_formula"], all["wavenumber_formula"]);
        // with another output beside them the gait is computed
        cells_of(&o, periodic, Some(&["wavenumber", "eigenvalue"]));
        assert_eq!(count(&PERIODIC_GAITS), g0 + 2);
    }
}
