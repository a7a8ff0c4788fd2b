//! The files `gait --out` writes for the other commands (`harmonics.toml`,
//! `coefficients.json`, `strain_log.csv`).

use crate::output::Table;
use crate::{Error, Result};
use peristalsis_dynamics::Body;
use serde_json::json;
use std::f64::consts::TAU;

/// The samples per period of `strain_log.csv`: its cubic spline reproduces
/// `ρ sin(2πk t/T + ϑ)` to about `(5/384)(2πk/M)⁴ ρ` (`3e-10 ρ` for k = 1).
pub const STRAIN_LOG_SAMPLES: usize = 512;
/// `strain_log.csv` is written up to this many segments (512 rows of N strains; a longer body is
/// replayed from `harmonics.toml`).
pub const STRAIN_LOG_MAX_SEGMENTS: usize = 5000;

/// A gait `ε_n(t) = ρ_n sin(2πk t/T + ϑ_n)` in the forms the other commands read unchanged
/// (`gait --out`): a `simulate` scenario of per-segment harmonics, a strain log over one period
/// for `simulate --gait-csv`, and the Fourier coefficients of `load-curve --coefficients-json`.
pub(super) struct Chain<'a> {
    pub(super) segments: usize,
    pub(super) length: f64,
    pub(super) p: crate::args::PValue,
    pub(super) period: f64,
    pub(super) harmonic: usize,
    pub(super) moduli: &'a [f64],
    pub(super) phases: &'a [f64],
    /// A heterogeneous body: its `lengths`, `mus`, `ps` and `passive` replace `length` and
    /// `p` in the files (the passive segments' amplitudes are 0).
    pub(super) body: Option<&'a Body>,
}

impl Chain<'_> {
    /// `peristalsis run harmonics.toml`: the gait replayed by the nonlinear dynamics. Harmonic k
    /// repeats k times in T: the scenario's period is T/k and it runs k periods, so its
    /// `displacement` is the displacement over T (`nonlinear_displacement_per_period`).
    pub(super) fn simulate_scenario(&self) -> String {
        let list = |v: &[f64]| {
            let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            format!("[{}]", items.join(", "))
        };
        let p = if self.p.0.is_infinite() {
            "\"inf\"".to_string()
        } else {
            format!("{:?}", self.p.0)
        };
        let body = match self.body {
            None => format!("length = {:?}\np = {p}", self.length),
            Some(b) => {
                let ps: Vec<String> = b
                    .exponents()
                    .iter()
                    .map(|e| {
                        if e.p().is_infinite() {
                            "\"inf\"".to_string()
                        } else {
                            format!("{:?}", e.p())
                        }
                    })
                    .collect();
                let passive: Vec<String> =
                    b.passive_segments().iter().map(|s| s.to_string()).collect();
                format!(
                    "lengths = {}\nmus = {}\nps = [{}]\npassive = [{}]",
                    list(b.lengths()),
                    list(b.mus()),
                    ps.join(", "),
                    passive.join(", ")
                )
            }
        };
        format!(
            "# The optimal gait of `peristalsis gait`, replayed by the nonlinear dynamics (eq. 11):\n\
             # eps_n(t) = amplitudes[n] sin(2 pi t / period + phases[n]).  Run: peristalsis run harmonics.toml\n\
             command = \"simulate\"\nsegments = {}\n{body}\nperiod = {:?}\nperiods = {}\namplitudes = {}\nphases = {}\n",
            self.segments,
            self.period / self.harmonic as f64,
            self.harmonic,
            list(self.moduli),
            list(self.phases)
        )
    }

    /// `{"coefficients": {"cos": [[a_nj]], "sin": [[b_nj]]}, ...}` with K = k harmonics:
    /// `ρ sin(kωt + ϑ) = ρ sin ϑ cos(kωt) + ρ cos ϑ sin(kωt)`, the lower harmonics zero.
    pub(super) fn coefficients_json(&self) -> Result<String> {
        let k = self.harmonic;
        let row = |x: f64| {
            let mut r = vec![0.0; k];
            r[k - 1] = x;
            r
        };
        let cos: Vec<Vec<f64>> = self
            .moduli
            .iter()
            .zip(self.phases)
            .map(|(r, t)| row(r * t.sin()))
            .collect();
        let sin: Vec<Vec<f64>> = self
            .moduli
            .iter()
            .zip(self.phases)
            .map(|(r, t)| row(r * t.cos()))
            .collect();
        let mut v = json!({
            "command": "gait",
            "segments": self.segments,
            "length": self.length,
            "p": self.p.to_json(),
            "period": self.period,
            "harmonics": k,
            "coefficients": {"cos": cos, "sin": sin},
        });
        if let Some(b) = self.body {
            let (lengths, mus, ps, passive) = crate::body::arrays(b);
            let ps: Vec<serde_json::Value> = ps.iter().map(|p| p.to_json()).collect();
            v["lengths"] = json!(lengths);
            v["mus"] = json!(mus);
            v["ps"] = json!(ps);
            v["passive"] = json!(passive);
        }
        Ok(serde_json::to_string_pretty(&v).map_err(Error::internal)? + "\n")
    }

    /// `t, eps_1, .., eps_N` at `t_j = jT/M`, `j = 0..M−1` (one period; `simulate --gait-csv
    /// FILE --period T` interpolates it periodically).
    pub(super) fn strain_log(&self) -> Table {
        let m = STRAIN_LOG_SAMPLES;
        let mut header = vec!["t".to_string()];
        header.extend((1..=self.segments).map(|i| format!("eps_{i}")));
        let rows = (0..m)
            .map(|j| {
                let t = self.period * j as f64 / m as f64;
                let mut row = Vec::with_capacity(self.segments + 1);
                row.push(t);
                for (r, ph) in self.moduli.iter().zip(self.phases) {
                    row.push(r * (TAU * self.harmonic as f64 * t / self.period + ph).sin());
                }
                row
            })
            .collect();
        Table::with_header(header, rows)
    }
}
