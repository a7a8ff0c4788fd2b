//! Options of the subcommands. Each struct is both a clap argument group (feature `clap`) and the serde shape
//! of a TOML scenario, so option names and scenario keys cannot drift apart.

use schemars::JsonSchema;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::PathBuf;

/// Output format of a command's result on stdout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// One JSON object.
    Json,
    /// The command's main table as CSV (simulate: the trajectory; wave: x1(t); gait: the
    /// per-segment gait; fang: the phases; optimize: the coefficients; load-curve: the curve).
    Csv,
    /// A human-readable summary.
    #[default]
    Table,
}

/// The friction exponent: a number ≥ 0 or `inf` (free slip / perfect grip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PValue(pub f64);

impl std::str::FromStr for PValue {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a number (use a number ≥ 0 or `inf`)"))?;
        if v.is_nan() || v < 0.0 {
            return Err(format!(
                "p = {s} is not allowed: p must be in [0, ∞] (use `inf` for the limit)"
            ));
        }
        Ok(PValue(v))
    }
}

impl<'de> Deserialize<'de> for PValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Int(i64),
            Text(String),
        }
        let v = match Raw::deserialize(d)? {
            Raw::Num(x) => x,
            Raw::Int(i) => i as f64,
            Raw::Text(s) => s.parse::<PValue>().map_err(serde::de::Error::custom)?.0,
        };
        if v.is_nan() || v < 0.0 {
            return Err(serde::de::Error::custom(format!(
                "p = {v} is not allowed: p must be in [0, ∞] (use inf for the limit)"
            )));
        }
        Ok(PValue(v))
    }
}

/// A number, or `"inf"` for p = ∞ (JSON has no infinity).
impl Serialize for PValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.is_infinite() {
            s.serialize_str("inf")
        } else {
            s.serialize_f64(self.0)
        }
    }
}

impl JsonSchema for PValue {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "PValue".into()
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A friction exponent p ≥ 0: a number, or \"inf\" for p = ∞.",
            "anyOf": [
                {"type": "number", "minimum": 0},
                {"const": "inf"}
            ]
        })
    }
}

impl PValue {
    /// The JSON the results give it: a number, or `"inf"`.
    pub fn to_json(self) -> serde_json::Value {
        if self.0.is_infinite() {
            serde_json::Value::from("inf")
        } else {
            serde_json::Value::from(self.0)
        }
    }
}

/// Shape of the travelling strain profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// ε = E0 cos(2π(X − ct)/λ)  (eq. 26)
    Smooth,
    /// ε = E0 on a part of length ξ of each wavelength, −E0 elsewhere (eq. 27)
    Square,
    /// ε = mean + Σ_k cos_k cos(2πk(X−ct)/λ) + sin_k sin(2πk(X−ct)/λ)
    Fourier,
}

/// `peristalsis wave`: the continuous crawler under a travelling wave.
#[derive(Debug, Clone, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct WaveArgs {
    /// Scenario files only: the subcommand name (dispatched on before this struct is parsed;
    /// declared so that `deny_unknown_fields` accepts it).
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(default)]
    #[allow(dead_code)]
    pub command: Option<String>,
    /// Profile shape
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub shape: Shape,
    /// Strain amplitude E0 (δ for the square wave); not for `fourier`
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.0, allow_negative_numbers = true)
    )]
    #[serde(default)]
    pub amplitude: f64,
    /// Wave speed c (the wave travels to the right for c > 0)
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub speed: f64,
    /// Reference length L of the body
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub length: f64,
    /// Wavelength λ of the profile [default: L, as in the paper]; the field may have at most
    /// 256 stationary points and jumps along the body, 2K·(L/λ + 1) for K harmonics (K = 1 for
    /// smooth and square): λ ≥ L/127 for those, and at most 64 harmonics at λ = L
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub wavelength: Option<f64>,
    /// Friction exponent p ≥ 0, or `inf`
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub p: PValue,
    /// Square wave only: length ξ of the extended part of each wavelength
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub xi: Option<f64>,
    /// Fourier profile only: mean strain
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.0, allow_negative_numbers = true)
    )]
    #[serde(default)]
    pub mean: f64,
    /// Fourier profile only: cosine coefficients, comma separated (at most 64 harmonics at
    /// λ = L; see --wavelength)
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', allow_hyphen_values = true)
    )]
    #[serde(default)]
    pub cos: Vec<f64>,
    /// Fourier profile only: sine coefficients, comma separated
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', allow_hyphen_values = true)
    )]
    #[serde(default)]
    pub sin: Vec<f64>,
    /// Friction coefficient μ > 0 (matters only with a force)
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub mu: f64,
    /// Constant external force F_e
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.0, allow_negative_numbers = true)
    )]
    #[serde(default)]
    pub force: f64,
    /// Final time (x1 is reported from 0 to t-end); at most 100 wave periods λ/|c| (beyond,
    /// the rounding of the phase X − ct can defeat the quadrature of eq. 5)
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub t_end: f64,
    /// Number of trajectory samples in [0, t-end] (at most 10⁶: each is a quadrature of eq. 5)
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 401))]
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Output format on stdout
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Format::Table))]
    #[serde(default)]
    pub format: Format,
    /// Directory for trajectory.csv and summary.json
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub out: Option<PathBuf>,
}

/// Interpolation of a tabulated strain log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum InterpolationArg {
    Linear,
    Cubic,
}

/// `peristalsis simulate`: the N-segment crawler.
#[derive(Debug, Clone, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct SimulateArgs {
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(default)]
    #[allow(dead_code)]
    pub command: Option<String>,
    /// Number of segments N [inferred from --gait-csv or --amplitudes if given there]; at most
    /// 10000 at --p inf (the exact perfect-grip envelope costs O(N²))
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub segments: Option<usize>,
    /// Reference length L of one segment (or --lengths)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "lengths",
            conflicts_with = "lengths"
        )
    )]
    #[serde(default)]
    pub length: Option<f64>,
    /// Friction exponent p ≥ 0, or `inf` (or --ps)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "ps",
            conflicts_with = "ps"
        )
    )]
    #[serde(default)]
    pub p: Option<PValue>,
    /// Heterogeneous body (issue 20): the reference length L_n of each segment, comma
    /// separated: N values, or one for all segments; instead of --length; a passive segment's amplitude must be 0 (--amplitudes) and it gets none from --amplitude
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "L1,..,LN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub lengths: Vec<f64>,
    /// Heterogeneous body: the friction coefficient μ_n > 0 of each segment: N values, or one
    /// for all segments [default: μ = 1 (gait) or --mu on every segment]
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "M1,..,MN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub mus: Vec<f64>,
    /// Heterogeneous body: the friction exponent p_n ≥ 0 (or `inf`) of each segment: N values,
    /// or one for all segments; instead of --p
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "P1,..,PN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub ps: Vec<PValue>,
    /// Heterogeneous body: passive segments (numbers 1..N, comma separated), whose strain is
    /// identically zero
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', value_name = "I,J,..")
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub passive: Vec<usize>,
    /// Peristalsis amplitude ρ in ε_n = ρ sin(2πt/T + nΔφ)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present_any = ["gait_csv", "amplitudes"]
        )
    )]
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Phase step Δφ (radians) between consecutive segments
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present_any = ["gait_csv", "amplitudes"]
        )
    )]
    #[serde(default)]
    pub phase_step: Option<f64>,
    /// Per-segment harmonics ε_n = m_n + A_n sin(2πt/T + φ_n): the amplitudes A_1..A_N, comma
    /// separated (what `gait` prints as `moduli`; N is inferred from the list)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            conflicts_with_all = ["amplitude", "phase_step", "gait_csv"],
            requires = "phases"
        )
    )]
    #[serde(default)]
    pub amplitudes: Vec<f64>,
    /// Per-segment harmonics: the phases φ_1..φ_N in radians, comma separated (`gait`'s
    /// `phases`)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            requires = "amplitudes"
        )
    )]
    #[serde(default)]
    pub phases: Vec<f64>,
    /// Per-segment harmonics: the mean strains m_1..m_N, comma separated [default: all 0]
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            requires = "amplitudes"
        )
    )]
    #[serde(default)]
    pub means: Vec<f64>,
    /// Period T of the gait (for --gait-csv: the period of the log); at least 1e-9 (the ODE
    /// integrator's smallest step is 2.2e-16 in this time unit)
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub period: f64,
    /// Number of periods K to simulate
    #[cfg_attr(feature = "clap", arg(long))]
    pub periods: usize,
    /// Constant external force F_e
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.0, allow_negative_numbers = true)
    )]
    #[serde(default)]
    pub force: f64,
    /// Friction coefficient μ > 0 (matters only with a force)
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub mu: f64,
    /// Strain log (CSV: columns t, eps_1..eps_N; header optional), used instead of
    /// --amplitude/--phase-step and interpolated periodically with period --period
    #[cfg_attr(feature = "clap", arg(long, conflicts_with_all = ["amplitude", "phase_step"]))]
    #[serde(default)]
    pub gait_csv: Option<PathBuf>,
    /// Interpolation of the strain log (with --gait-csv only) [default: cubic]
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    #[serde(default)]
    pub interpolation: Option<InterpolationArg>,
    /// Relative tolerance of the ODE integrator
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1e-10, allow_negative_numbers = true)
    )]
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Trajectory samples per period
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 100))]
    #[serde(default = "default_spp")]
    pub samples_per_period: usize,
    /// With --out, also write nodes.csv: every node's position x_0..x_N (length units) at the
    /// trajectory's times, x_k = x_0 + L·Σ_{n≤k}(1 + ε_n) (eq. 9)
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub nodes: bool,
    /// Output format on stdout
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Format::Table))]
    #[serde(default)]
    pub format: Format,
    /// Directory for trajectory.csv and summary.json (and nodes.csv with --nodes)
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub out: Option<PathBuf>,
}

/// `peristalsis run`: a scenario file.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct RunArgs {
    /// The TOML scenario
    pub file: PathBuf,
    /// Override the scenario's output format
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    pub format: Option<Format>,
    /// Override the scenario's output directory
    #[cfg_attr(feature = "clap", arg(long))]
    pub out: Option<PathBuf>,
}

/// One value or a list of values (`mus = 2` or `mus = [1, 2, 1]`), each entry's errors
/// naming its position.
fn one_or_many<'de, D, T>(d: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: serde::de::DeserializeOwned,
{
    let v = toml::Value::deserialize(d)?;
    let entry = |x: toml::Value| T::deserialize(x).map_err(|e| e.message().trim().to_string());
    match v {
        toml::Value::Array(items) => items
            .into_iter()
            .enumerate()
            .map(|(i, x)| {
                entry(x).map_err(|e| {
                    serde::de::Error::custom(format!(
                        "entry {} (segment {}): {e}; expected a list with one value per segment, or one value",
                        i + 1,
                        i + 1
                    ))
                })
            })
            .collect(),
        x => entry(x)
            .map(|e| vec![e])
            .map_err(|e| serde::de::Error::custom(format!("{e}; expected one value or a list (one per segment)"))),
    }
}

fn one() -> f64 {
    1.0
}
fn default_samples() -> usize {
    401
}
fn default_rtol() -> f64 {
    1e-10
}
fn default_spp() -> usize {
    100
}

/// A cost matrix of eq. (17).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum CostArg {
    Zero,
    Identity,
    /// G = D(0) + w I
    Dissipation,
}

/// Eigensolver of `peristalsis gait`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SolverArg {
    Dense,
    Structured,
    #[default]
    Auto,
}

/// Direction of motion of the reported gait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum DirectionArg {
    #[default]
    Right,
    Left,
}

/// `peristalsis gait`: the optimal gait in the small-deformation regime.
#[derive(Debug, Clone, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct GaitArgs {
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(default)]
    #[allow(dead_code)]
    pub command: Option<String>,
    /// Number of segments N ≥ 2
    #[cfg_attr(feature = "clap", arg(long))]
    pub segments: usize,
    /// Reference length L of one segment (or --lengths)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "lengths",
            conflicts_with = "lengths"
        )
    )]
    #[serde(default)]
    pub length: Option<f64>,
    /// Friction exponent p ≥ 0, p ≠ 1, finite (or --ps)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "ps",
            conflicts_with = "ps"
        )
    )]
    #[serde(default)]
    pub p: Option<PValue>,
    /// Heterogeneous body (issue 20): the reference length L_n of each segment, comma
    /// separated: N values, or one for all segments; instead of --length
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "L1,..,LN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub lengths: Vec<f64>,
    /// Heterogeneous body: the friction coefficient μ_n > 0 of each segment: N values, or one
    /// for all segments [default: μ = 1 (gait) or --mu on every segment]
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "M1,..,MN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub mus: Vec<f64>,
    /// Heterogeneous body: the friction exponent p_n ≥ 0 (or `inf`) of each segment: N values,
    /// or one for all segments; instead of --p
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "P1,..,PN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub ps: Vec<PValue>,
    /// Heterogeneous body: passive segments (numbers 1..N, comma separated), whose strain is
    /// identically zero
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', value_name = "I,J,..")
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub passive: Vec<usize>,
    /// Weight w of the control cost in G = D(0) + w I
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub w: f64,
    /// Cost matrix A of the strain term ∫ Aε·ε
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = CostArg::Zero))]
    #[serde(default = "zero_cost")]
    pub a: CostArg,
    /// Cost matrix B of the rate term ∫ Bε̇·ε̇
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = CostArg::Dissipation))]
    #[serde(default = "dissipation_cost")]
    pub b: CostArg,
    /// Period T of the gait
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub period: f64,
    /// Cost c per period (eq. 17)
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub cost: f64,
    /// Direction of motion of the reported gait
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = DirectionArg::Right))]
    #[serde(default)]
    pub direction: DirectionArg,
    /// The periodic (infinite) crawler: Σε_n = 0, circulant u-matrices, exact peristalsis
    /// (supports a = zero with b = dissipation or identity)
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub periodic: bool,
    /// Eigensolver: dense (O(N³)), structured (Fourier modes + rank-2 edge correction,
    /// O(N log N)) or auto (structured from `AUTO_THRESHOLD` segments on)
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = SolverArg::Auto, help = solver_help()))]
    #[serde(default)]
    pub solver: SolverArg,
    /// Also report the K best gaits (the near-optimal band) and the gap after them (a = zero)
    #[cfg_attr(feature = "clap", arg(long, value_name = "K"))]
    #[serde(default)]
    pub band: Option<usize>,
    /// Leave the per-segment arrays out of the JSON (with --out they are still written as
    /// CSV; field.csv is not written)
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub summary: bool,
    /// Time samples per period in field.csv (also spelled `--samples-per-period`, the name
    /// `simulate` uses for its trajectory samples)
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 50, visible_alias = "samples-per-period")
    )]
    #[serde(default = "default_field_samples", alias = "samples-per-period")]
    pub field_samples: usize,
    /// Output format on stdout
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Format::Table))]
    #[serde(default)]
    pub format: Format,
    /// Directory for gait.csv, field.csv, summary.json and the files the other commands read:
    /// harmonics.toml (`peristalsis run`), strain_log.csv (`simulate --gait-csv`) and
    /// coefficients.json (`load-curve --coefficients-json`)
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub out: Option<PathBuf>,
}

fn zero_cost() -> CostArg {
    CostArg::Zero
}
fn dissipation_cost() -> CostArg {
    CostArg::Dissipation
}
fn default_field_samples() -> usize {
    50
}

/// `peristalsis fang`: the harmonic gaits of Fang et al. (2015) against the eigen gait (§4.1).
#[derive(Debug, Clone, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct FangArgs {
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(default)]
    #[allow(dead_code)]
    pub command: Option<String>,
    /// Number of segments N, 2 ≤ N ≤ 1000 (each start is O(N³))
    #[cfg_attr(feature = "clap", arg(long))]
    pub segments: usize,
    /// Reference length L of one segment
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub length: f64,
    /// Friction exponent p ≥ 0, p ≠ 1, finite
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub p: PValue,
    /// Strain amplitude a of ε_n = a sin(2πt/T + η_n), 0 < a < 1
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub amplitude: f64,
    /// Period T
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub period: f64,
    /// Random starts of the phase optimiser (run in parallel; at most 10000)
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 8))]
    #[serde(default = "default_starts")]
    pub starts: usize,
    /// Seed of the starts
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0))]
    #[serde(default)]
    pub seed: u64,
    /// Output format on stdout
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Format::Table))]
    #[serde(default)]
    pub format: Format,
    /// Directory for phases.csv and summary.json
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub out: Option<PathBuf>,
}

fn default_starts() -> usize {
    8
}

/// `peristalsis optimize`: the optimal gait at large deformations (problem 29), with K
/// harmonics per segment, optionally under a constant load.
#[derive(Debug, Clone, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct OptimizeArgs {
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(default)]
    #[allow(dead_code)]
    pub command: Option<String>,
    /// Number of segments N ≥ 2, with N·K ≤ 1000 (the optimizer's Newton steps are O((NK)³))
    #[cfg_attr(feature = "clap", arg(long))]
    pub segments: usize,
    /// Reference length L of one segment (or --lengths)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "lengths",
            conflicts_with = "lengths"
        )
    )]
    #[serde(default)]
    pub length: Option<f64>,
    /// Friction exponent p ≥ 0, p ≠ 1, finite (or --ps)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "ps",
            conflicts_with = "ps"
        )
    )]
    #[serde(default)]
    pub p: Option<PValue>,
    /// Weight w ≥ 0 of the control cost in G(ε) = D(ε) + w I
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub w: f64,
    /// Exact nonlinear cost c = ∫ ε̇·(D(ε) + wI) ε̇ dt per period (eq. 28)
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    pub cost: f64,
    /// Harmonics K ≥ 1 per segment: ε_n = Σ_k a_nk cos(2πkt/T) + b_nk sin(2πkt/T);
    /// N·K ≤ 1000
    #[cfg_attr(feature = "clap", arg(long))]
    pub harmonics: usize,
    /// Period T of the gait
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub period: f64,
    /// Constant external force F_e (negative: a load dragged behind a crawler moving right)
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.0, allow_negative_numbers = true)
    )]
    #[serde(default)]
    pub force: f64,
    /// Friction coefficient μ > 0: alone it matters only with a force; with --mus it is the
    /// cost's unit (the friction power in units of μ, the coefficients entering as μ_n/μ)
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub mu: f64,
    /// Admissibility margin m, 0 < m < 1: the gait keeps 1 + ε ≥ m
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.1, allow_negative_numbers = true)
    )]
    #[serde(default = "default_margin")]
    pub margin: f64,
    /// Relative projected gradient at which the optimizer has converged
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1e-10, allow_negative_numbers = true)
    )]
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Newton iterations per continuation stage (at most 10000)
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 100))]
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// Heterogeneous body (issue 20): the reference length L_n of each segment, comma
    /// separated: N values, or one for all segments; instead of --length
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "L1,..,LN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub lengths: Vec<f64>,
    /// Heterogeneous body: the friction coefficient μ_n > 0 of each segment: N values, or one
    /// for all segments [default: μ = 1 (gait) or --mu on every segment]
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "M1,..,MN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub mus: Vec<f64>,
    /// Heterogeneous body: the friction exponent p_n ≥ 0 (or `inf`) of each segment: N values,
    /// or one for all segments; instead of --p
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "P1,..,PN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub ps: Vec<PValue>,
    /// Heterogeneous body: passive segments (numbers 1..N, comma separated), whose strain is
    /// identically zero
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', value_name = "I,J,..")
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub passive: Vec<usize>,
    /// Output format on stdout
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Format::Table))]
    #[serde(default)]
    pub format: Format,
    /// Directory for coefficients.csv and summary.json
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub out: Option<PathBuf>,
}

fn default_margin() -> f64 {
    0.1
}
fn default_tolerance() -> f64 {
    1e-10
}
fn default_max_iterations() -> usize {
    100
}

/// `peristalsis load-curve`: displacement per period against a constant external force, and
/// the stall force, for any gait.
#[derive(Debug, Clone, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct LoadCurveArgs {
    #[cfg_attr(feature = "clap", arg(skip))]
    #[serde(default)]
    #[allow(dead_code)]
    pub command: Option<String>,
    /// Number of segments N [inferred from --gait-csv or --coefficients-json if given there]
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub segments: Option<usize>,
    /// Reference length L of one segment (or --lengths)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "lengths",
            conflicts_with = "lengths"
        )
    )]
    #[serde(default)]
    pub length: Option<f64>,
    /// Friction exponent p ≥ 0, or `inf` (or --ps)
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            allow_negative_numbers = true,
            required_unless_present = "ps",
            conflicts_with = "ps"
        )
    )]
    #[serde(default)]
    pub p: Option<PValue>,
    /// Peristalsis amplitude ρ in ε_n = ρ sin(2πt/T + nΔφ)
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// Phase step Δφ (radians) between consecutive segments
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub phase_step: Option<f64>,
    /// Period T of the gait [default with --coefficients-json: the file's `period`]
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub period: Option<f64>,
    /// Strain log (CSV: columns t, eps_1..eps_N), interpolated periodically with --period
    #[cfg_attr(feature = "clap", arg(long, conflicts_with_all = ["amplitude", "phase_step", "coefficients_json"]))]
    #[serde(default)]
    pub gait_csv: Option<PathBuf>,
    /// Interpolation of the strain log (with --gait-csv only) [default: cubic]
    #[cfg_attr(feature = "clap", arg(long, value_enum))]
    #[serde(default)]
    pub interpolation: Option<InterpolationArg>,
    /// A gait as Fourier coefficients: the summary.json of `peristalsis optimize` (or any JSON
    /// with "coefficients": {"cos": [[a_nk]], "sin": [[b_nk]]}; key "eigen_gait_coefficients"
    /// with --eigen-gait)
    #[cfg_attr(feature = "clap", arg(long, conflicts_with_all = ["amplitude", "phase_step"]))]
    #[serde(default)]
    pub coefficients_json: Option<PathBuf>,
    /// With --coefficients-json only: use the file's rescaled eigen gait instead of the optimum
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub eigen_gait: bool,
    /// Friction coefficient μ > 0
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    #[serde(default = "one")]
    pub mu: f64,
    /// Smallest force of the curve [default: the range covering 0 and 1.25 × the stall force]
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub force_min: Option<f64>,
    /// Largest force of the curve [default: see --force-min]
    #[cfg_attr(feature = "clap", arg(long, allow_negative_numbers = true))]
    #[serde(default)]
    pub force_max: Option<f64>,
    /// Forces on the curve (equispaced, ≥ 2)
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 21))]
    #[serde(default = "default_points")]
    pub points: usize,
    /// Heterogeneous body (issue 20): the reference length L_n of each segment, comma
    /// separated: N values, or one for all segments; instead of --length
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "L1,..,LN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub lengths: Vec<f64>,
    /// Heterogeneous body: the friction coefficient μ_n > 0 of each segment: N values, or one
    /// for all segments [default: μ = 1 (gait) or --mu on every segment]
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "M1,..,MN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub mus: Vec<f64>,
    /// Heterogeneous body: the friction exponent p_n ≥ 0 (or `inf`) of each segment: N values,
    /// or one for all segments; instead of --p
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "P1,..,PN"
        )
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub ps: Vec<PValue>,
    /// Heterogeneous body: passive segments (numbers 1..N, comma separated), whose strain is
    /// identically zero
    #[cfg_attr(
        feature = "clap",
        arg(long, value_delimiter = ',', value_name = "I,J,..")
    )]
    #[serde(default, deserialize_with = "one_or_many")]
    pub passive: Vec<usize>,
    /// Output format on stdout
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t = Format::Table))]
    #[serde(default)]
    pub format: Format,
    /// Directory for load_curve.csv and summary.json
    #[cfg_attr(feature = "clap", arg(long))]
    #[serde(default)]
    pub out: Option<PathBuf>,
}

fn default_points() -> usize {
    21
}

/// The help of `--solver`, with the measured threshold of `Solver::Auto`.
#[cfg(feature = "clap")]
fn solver_help() -> String {
    format!(
        "Eigensolver: dense (O(N³), N ≤ {}), structured (Fourier modes + rank-2 edge \
         correction, O(N log N)) or auto (structured from N ≥ {} segments); not with --periodic",
        crate::limits::DENSE_MAX_SEGMENTS,
        peristalsis_optim::AUTO_THRESHOLD
    )
}

macro_rules! scalar_body {
    ($($t:ty),*) => {$(
        impl $t {
            /// The scalar length `L` (after [`crate::body::resolve`]; NaN, refused by every
            /// check, if only `lengths` was given).
            pub fn length(&self) -> f64 {
                self.length.unwrap_or(f64::NAN)
            }
            /// The scalar exponent `p` (after [`crate::body::resolve`]; NaN if only `ps` was
            /// given).
            pub fn p(&self) -> PValue {
                self.p.unwrap_or(PValue(f64::NAN))
            }
            /// Whether any of `lengths`, `mus`, `ps`, `passive` is given.
            pub fn has_body_options(&self) -> bool {
                crate::body::given(&self.lengths, &self.mus, &self.ps, &self.passive)
            }
        }
    )*};
}
scalar_body!(GaitArgs, SimulateArgs, OptimizeArgs, LoadCurveArgs);
