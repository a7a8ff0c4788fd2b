//! Limits checked before a command allocates or starts long work: the memory it would need
//! against the memory this process can still get, and caps on work that cannot finish in
//! reasonable time. A refusal is an error naming the option, what it would cost and the limit,
//! so that nothing a user can type ends in an allocation abort or an unbounded run.
//!
//! **Memory.** Each command adds up the sizes of what it allocates ([`Need`]), per element,
//! from the sizes of its vectors and tables: the per-element figures below are the peak
//! resident memory measured with `/usr/bin/time -f %M` on the release binary at 10⁶ elements
//! (or N = 2000 for the dense solver), rounded up by about 1.5× (`benches/README.md` records
//! how the solvers use memory; the figures here are for refusals, not for accounting). The
//! memory available is the smaller of the kernel's `MemAvailable` (`/proc/meminfo`) and what
//! the address-space limit (`ulimit -v`, `RLIMIT_AS` in `/proc/self/limits`) leaves above the
//! process's current size (`VmSize` in `/proc/self/status`). Where neither is known (not
//! Linux) nothing is refused.

use crate::{Error, Result};

/// Bytes per segment of a discrete-crawler simulation: the strains, rates, weights and
/// workspace of eq. (11) in the integrator and the quadrature (measured 72 B at N = 10⁶).
pub const SIMULATE_PER_SEGMENT: f64 = 110.0;
/// Bytes per trajectory sample: the library's four vectors, the CSV table's row and its text
/// (measured 200 B for `simulate` and `wave` at 10⁶ samples).
pub const PER_SAMPLE: f64 = 300.0;
/// Bytes per segment of the structured and the periodic gait solvers (measured 135 B at
/// N = 10⁶ and 4·10⁶).
pub const STRUCTURED_PER_SEGMENT: f64 = 200.0;
/// Bytes per segment of the per-segment arrays of a gait in the JSON (moduli, phases, steps,
/// IPD errors as text and as JSON values; measured 300 B at N = 10⁶).
pub const GAIT_JSON_PER_SEGMENT: f64 = 450.0;
/// Bytes per segment of each further gait of `--band` (its eigenvector, moduli and phases;
/// measured 150 B at N = 10⁶, K = 5).
pub const BAND_PER_SEGMENT: f64 = 250.0;
/// Bytes per entry N² of the dense gait solver (the pencil, its Cholesky factor, the reduced
/// matrix and the eigensolver's workspace; measured 93 B at N = 2000, 164 B with a band).
pub const DENSE_PER_ENTRY: f64 = 250.0;
/// Bytes per row of a CSV table of a few numbers (the row and its text).
pub const PER_ROW: f64 = 300.0;
/// Bytes per force of `load-curve` (two vectors, JSON arrays, the table; measured 260 B).
pub const PER_FORCE: f64 = 400.0;
/// Bytes per (N·K)² of `optimize` (its dense Hessian, KKT matrix and quadrature tables;
/// measured 0.9–2 kB).
pub const OPTIMIZE_PER_UNKNOWN2: f64 = 3000.0;
/// Bytes per N² of `fang` (the dense eigen gait and the phase optimiser's matrices).
pub const FANG_PER_ENTRY: f64 = 250.0;

/// Largest N for `gait --solver dense`: O(N³) work (6.6 s at N = 2000 on a 2-core EPYC, so
/// about 2 minutes at 5000); the structured solver takes any N.
pub const DENSE_MAX_SEGMENTS: usize = 5000;
/// Largest N·K for `optimize` (2NK unknowns; 15 s at N·K = 320 and about 8× per doubling:
/// some 10 minutes at 1000).
pub const OPTIMIZE_MAX_UNKNOWNS: usize = 1000;
/// Largest `--max-iterations` of `optimize` (Newton steps per continuation stage; it converges
/// in tens).
pub const OPTIMIZE_MAX_ITERATIONS: usize = 10_000;
/// Largest N for `fang` (each start is O(N³): 12 s at N = 400, minutes at 1000).
pub const FANG_MAX_SEGMENTS: usize = 1000;
/// Largest `--starts` for `fang` (about 25 ms per start at N = 25, 12 s at N = 400).
pub const FANG_MAX_STARTS: usize = 10_000;
/// Largest `--samples` for `wave` (each sample is a space quadrature of eq. 5 and a piece of
/// the time quadrature: about 0.3 ms, so 10⁶ samples take about 5 minutes).
pub const WAVE_MAX_SAMPLES: usize = 1_000_000;
/// Largest number of stationary points and jumps of the strain field along the body for
/// `wave`, counted by the bound `2K·(L/λ + 1)` (a Fourier profile of `K` harmonics has at most
/// `2K` stationary points a wavelength; the smooth and square waves count as `K = 1`). Each one
/// ends a piece of the space quadrature of eq. (5) at every evaluation of the velocity, and
/// moves the pieces of the time quadrature, so the work grows faster than this count (measured
/// at p = 10 with 401 samples on a 2-core machine: 10 s at K = 16 and 235 s at K = 64 with
/// λ = L; the smooth wave at p = 2: 19 s at λ = L/100, over 5 minutes at λ = L/1000). 256 admits
/// 64 harmonics at λ = L and the smooth wave down to λ ≈ L/127.
pub const WAVE_MAX_FEATURES: f64 = 256.0;
/// Largest t-end of `wave`, in wave periods λ/|c|: the field's phase X − ct is evaluated at
/// the sample times, and its rounding (ε·|c|t) moves the field's stationary points off the
/// quadrature's partition; the quadrature of eq. (5) then fails to converge at every sample
/// count (observed from 1.5·10⁴ periods at p = 0 and 2, 4.5·10⁴ at p = 100; 100 leaves two
/// orders of margin). x1 is exactly periodic plus a drift, so a longer run adds nothing that
/// `displacement_per_period` does not say. (At p = ∞ the smooth wave also fails at particular
/// sample times, e.g. 3000 samples of t-end = 4: a limit of the library's p = ∞ time quadrature
/// near t = T/2, not of t-end.)
pub const WAVE_MAX_PERIODS: f64 = 100.0;
/// Smallest period of `simulate`: the ODE integrator's smallest step is f64 epsilon
/// (2.2e-16) in the time unit of the period, and a period holds up to ~10⁴ steps for a rough
/// strain history; below 1e-9 the integrator stalls (`Step size is too small` from about
/// 1e-14 on; at 1e-300 it ran its 10⁷ steps at t = 0). Without a force eq. (11) is
/// rate-independent, so the period only sets the time unit.
pub const SIMULATE_MIN_PERIOD: f64 = 1e-9;
/// Largest period of `simulate`: the times of the trajectory (up to `periods · T`) and the
/// integrator's trial steps must stay inside f64. At `T = 1e308` the end time or a trial step
/// overflowed (`non-finite x0 at inf`, or the integrator stopped at its own time); up to
/// 1e305 IPD runs gave the displacement per period of `T = 1` to 1e-10 (rtol). Without a
/// force the period only sets the time unit.
pub const SIMULATE_MAX_PERIOD: f64 = 1e300;
/// Most segments of a crawler at `p = inf` (`simulate`, `load-curve`, `animate`): the exact
/// lower envelope of the strains costs `O(N)` per change of the gripping segment, and IPD
/// peristalsis changes it `N` times a period.
pub const GRIP_MAX_SEGMENTS: usize = 10_000;
/// Bytes per output cell of a sweep (its key and text in the checkpoint and the CSV).
pub const SWEEP_PER_CELL: f64 = 200.0;

/// Needs below this many bytes (16 MiB) are not checked against the memory available: a
/// process that runs at all has that much room, and small calls skip the reads of `/proc`.
pub const UNCHECKED_NEED: f64 = 16.0 * 1024.0 * 1024.0;

/// The memory this process can still allocate, and where the figure comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Memory {
    /// `MemAvailable` of `/proc/meminfo`, bytes.
    pub physical: Option<f64>,
    /// The soft `RLIMIT_AS` (`ulimit -v`), bytes, if not unlimited.
    pub address_space: Option<f64>,
    /// The process's current address-space size (`VmSize`), bytes.
    pub in_use: Option<f64>,
}

impl Memory {
    /// Reads the limits of this process (Linux `/proc`; all `None` elsewhere).
    pub fn current() -> Memory {
        let kb_field = |file: &str, key: &str| -> Option<f64> {
            let text = std::fs::read_to_string(file).ok()?;
            let line = text.lines().find(|l| l.starts_with(key))?;
            let kb: f64 = line[key.len()..]
                .trim()
                .trim_end_matches("kB")
                .trim()
                .parse()
                .ok()?;
            Some(kb * 1024.0)
        };
        let address_space = std::fs::read_to_string("/proc/self/limits")
            .ok()
            .and_then(|t| {
                let line = t.lines().find(|l| l.starts_with("Max address space"))?;
                let soft = line["Max address space".len()..]
                    .split_whitespace()
                    .next()?;
                soft.parse::<f64>().ok()
            });
        Memory {
            physical: kb_field("/proc/meminfo", "MemAvailable:"),
            address_space,
            in_use: kb_field("/proc/self/status", "VmSize:"),
        }
    }

    /// Bytes that may still be allocated: the smaller of the physical memory available and the
    /// room under the address-space limit (infinite if neither is known).
    pub fn available(&self) -> f64 {
        let room = self
            .address_space
            .map(|l| (l - self.in_use.unwrap_or(0.0)).max(0.0));
        match (self.physical, room) {
            (Some(p), Some(r)) => p.min(r),
            (Some(p), None) => p,
            (None, Some(r)) => r,
            (None, None) => f64::INFINITY,
        }
    }

    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(p) = self.physical {
            parts.push(format!("physical memory available {}", bytes(p)));
        }
        match self.address_space {
            Some(l) => parts.push(format!(
                "address-space limit (ulimit -v) {}, {} of it in use",
                bytes(l),
                bytes(self.in_use.unwrap_or(0.0))
            )),
            None => parts.push("no address-space limit".into()),
        }
        parts.join("; ")
    }
}

/// `1.5 GB`, `300 MB`, `12 kB`, `512 B` (decimal units).
pub fn bytes(x: f64) -> String {
    if !x.is_finite() {
        return "unbounded".into();
    }
    for (unit, size) in [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if x >= size {
            return format!("{:.1} {unit}", x / size);
        }
    }
    format!("{x:.0} B")
}

/// The memory a computation needs, term by term, each with the option that drives it.
#[derive(Debug, Clone, Default)]
pub struct Need {
    terms: Vec<Term>,
}

#[derive(Debug, Clone)]
struct Term {
    /// Where the option came from (`option --segments`, `FILE:LINE:COL: key `segments``).
    at: String,
    /// `segments = 100000000`.
    setting: String,
    /// What the bytes are for.
    what: String,
    bytes: f64,
}

impl Need {
    pub fn new() -> Need {
        Need::default()
    }

    /// Adds `bytes` (computed in f64, so no size overflows) for `what`, driven by the option
    /// described by `at` with the value `setting`.
    pub fn add(
        mut self,
        at: String,
        setting: impl Into<String>,
        what: impl Into<String>,
        bytes: f64,
    ) -> Need {
        self.terms.push(Term {
            at,
            setting: setting.into(),
            what: what.into(),
            bytes,
        });
        self
    }

    /// Every term `k` times (what runs `k` times at once), `why` appended to what it is for.
    pub fn scaled(self, k: f64, why: &str) -> Need {
        Need {
            terms: self
                .terms
                .into_iter()
                .map(|t| Term {
                    bytes: t.bytes * k,
                    what: format!("{} {why}", t.what),
                    ..t
                })
                .collect(),
        }
    }

    /// Total bytes.
    pub fn total(&self) -> f64 {
        self.terms.iter().map(|t| t.bytes).sum()
    }

    /// Refuses the computation when it needs more than `memory` has: the error names the
    /// option of the largest term, the estimate and the memory available.
    pub fn check_against(&self, memory: &Memory) -> Result<()> {
        let total = self.total();
        let available = memory.available();
        if !(total > available) {
            return Ok(());
        }
        let big = self
            .terms
            .iter()
            .max_by(|a, b| a.bytes.total_cmp(&b.bytes))
            .expect("a positive total has a term");
        let all = if self.terms.len() > 1 {
            format!("; {} in all", bytes(total))
        } else {
            String::new()
        };
        Err(Error::Limit {
            key: big.setting.split_once(" = ").map(|(k, _)| k.to_string()),
            at: big.at.clone(),
            message: format!(
                "{} needs about {} of memory ({}{all}), more than the {} available ({}); lower it",
                big.setting,
                bytes(big.bytes),
                big.what,
                bytes(available),
                memory.describe()
            ),
        })
    }

    /// [`check_against`](Self::check_against) the memory of this process now. A need under
    /// [`UNCHECKED_NEED`] is accepted without reading `/proc` (three files, about 10 µs: a
    /// third of the overhead of a small call from Python).
    pub fn check(&self) -> Result<()> {
        if self.total() < UNCHECKED_NEED {
            return Ok(());
        }
        self.check_against(&Memory::current())
    }
}

/// Refuses `value` above `cap` for the option described by `at`: `why` says what the cap
/// protects (it is stated in the option's `--help` too).
pub fn cap(at: &str, key: &str, value: usize, cap: usize, why: &str) -> Result<()> {
    if value > cap {
        return Err(Error::Limit {
            key: Some(key.to_string()),
            at: at.to_string(),
            message: format!("{key} = {value} is above the limit of {cap}: {why} (see --help)"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn available_is_the_smaller_room() {
        let m = Memory {
            physical: Some(8e9),
            address_space: Some(3e9),
            in_use: Some(1e9),
        };
        assert_eq!(m.available(), 2e9);
        let m = Memory {
            physical: Some(1e9),
            address_space: None,
            in_use: Some(5e9),
        };
        assert_eq!(m.available(), 1e9);
        let none = Memory {
            physical: None,
            address_space: None,
            in_use: None,
        };
        assert_eq!(none.available(), f64::INFINITY);
    }

    #[test]
    fn a_refusal_names_the_largest_term_and_the_limit() {
        let m = Memory {
            physical: Some(4e9),
            address_space: Some(2e9),
            in_use: Some(0.5e9),
        };
        let need = Need::new()
            .add("option --periods".into(), "periods = 10", "trajectory", 1e6)
            .add(
                "option --segments".into(),
                "segments = 100000000",
                "strains",
                11e9,
            );
        let e = need.check_against(&m).unwrap_err().to_string();
        for s in [
            "option --segments",
            "segments = 100000000",
            "11.0 GB",
            "1.5 GB available",
            "ulimit -v",
        ] {
            assert!(e.contains(s), "{s}: {e}");
        }
        assert!(
            Need::new()
                .add("x".into(), "x = 1", "y", 1.4e9)
                .check_against(&m)
                .is_ok()
        );
    }

    #[test]
    fn this_process_reads_its_limits() {
        let m = Memory::current();
        if cfg!(target_os = "linux") {
            assert!(m.physical.is_some_and(|p| p > 0.0));
            assert!(m.in_use.is_some_and(|u| u > 0.0));
        }
        assert!(m.available() > 0.0);
    }

    #[test]
    fn sizes_read_as_text() {
        assert_eq!(bytes(11e9), "11.0 GB");
        assert_eq!(bytes(2.5e6), "2.5 MB");
        assert_eq!(bytes(12.0), "12 B");
        assert_eq!(bytes(f64::INFINITY), "unbounded");
    }
}
