//! `peristalsis wave`: the continuous crawler of section 2.1 under a travelling wave.
//!
//! ```
//! use peristalsis::results::Direction;
//! use peristalsis::scenario::{Scenario, Source};
//!
//! // the smooth wave of eq. (26) at p = 2 (Figure 4)
//! let src = Source::inline(
//!     "command = \"wave\"\nshape = \"smooth\"\namplitude = 0.6\nspeed = 1.5\nlength = 1.0\np = 2\nt-end = 4.0\nsamples = 41\n",
//! );
//! let Scenario::Wave(args) = Scenario::parse(&src)? else { unreachable!() };
//! let r = peristalsis::wave::run(&args, Some(&src), false)?.result;
//! // p > 1: the body moves against the wave, at the speed of the closed form of section 3.1
//! assert_eq!(r.direction, Direction::Retrograde);
//! let exact = r.closed_form.expect("λ = L, c > 0, no force: the paper has a closed form");
//! assert!((r.mean_velocity - exact.mean_velocity).abs() <= 1e-8 * exact.mean_velocity.abs());
//! assert!((r.x_final - exact.x_final).abs() <= 1e-8 * exact.x_final.abs());
//! # Ok::<(), peristalsis::Error>(())
//! ```

use crate::args::{Shape, WaveArgs};
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::{ClosedForm, Direction, WaveResult};
use crate::scenario::{Source, describe};
use crate::{Error, Result};
use peristalsis_dynamics::closed_form;
use peristalsis_dynamics::{ContinuousCrawler, DynamicsError};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{KinematicsError, Profile, TravellingWave};

/// Turns a library error into a message naming the option or the scenario key.
pub fn explain(e: DynamicsError, src: Option<&Source>) -> Error {
    match &e {
        DynamicsError::InvalidParameter {
            name,
            value,
            allowed,
        }
        | DynamicsError::Kinematics(KinematicsError::InvalidParameter {
            name,
            value,
            allowed,
        }) => {
            let key = match *name {
                "profile coefficient" => "cos",
                "profile sine coefficients" => "sin",
                other => other,
            };
            Error::invalid(
                src,
                key,
                format!("{key} = {value:?} is not allowed: {allowed}"),
            )
        }
        _ => Error::from(e),
    }
}

/// The computation behind the subcommand: its JSON summary and its CSV table.
pub fn compute(a: &WaveArgs, src: Option<&Source>, tables: bool) -> Result<Computed> {
    run(a, src, tables)?.into_computed()
}

/// The computation behind the subcommand: its typed result and the trajectory table.
pub fn run(a: &WaveArgs, src: Option<&Source>, _tables: bool) -> Result<Outcome<WaveResult>> {
    needs(a, src)?.check()?;
    let friction = PModel::new(a.p.0).map_err(|e| Error::invalid(src, "p", e))?;
    let wavelength = a.wavelength.unwrap_or(a.length);
    let profile = match a.shape {
        Shape::Smooth => Profile::Cosine {
            amplitude: a.amplitude,
        },
        Shape::Square => Profile::Square {
            delta: a.amplitude,
            xi: a.xi.ok_or_else(|| {
                Error::invalid(src, "xi", "the square wave needs xi, the length of the extended part (0 < xi < wavelength)")
            })?,
        },
        Shape::Fourier => {
            if a.cos.len() != a.sin.len() {
                return Err(Error::invalid(src, "sin", format!("{} cosine but {} sine coefficients; give the same number (pad with 0)", a.cos.len(), a.sin.len())));
            }
            Profile::Fourier {
                mean: a.mean,
                cos: a.cos.clone(),
                sin: a.sin.clone(),
            }
        }
    };
    if a.speed == 0.0 {
        return Err(Error::invalid(
            src,
            "speed",
            "speed = 0 is not allowed: a standing field does not propel the body (give c ≠ 0)",
        ));
    }
    let field =
        TravellingWave::new(profile, wavelength, a.speed, a.length).map_err(|e| match e {
            KinematicsError::InadmissibleField { .. } => Error::invalid(
                src,
                if a.shape == Shape::Fourier {
                    "cos"
                } else {
                    "amplitude"
                },
                e,
            ),
            other => explain(other.into(), src),
        })?;
    let crawler = ContinuousCrawler::new(field, friction, a.mu).map_err(|e| explain(e, src))?;
    let traj = crawler
        .trajectory(a.t_end, a.samples, a.force)
        .map_err(|e| match e {
            DynamicsError::QuadratureNotConverged { .. } => Error::numerical(format!(
                "{e}, evaluating x1 at the {} sample times of [0, {}] ({}; {}); other sample times may avoid the instant at fault",
                a.samples,
                a.t_end,
                describe(src, "samples"),
                describe(src, "t-end")
            )),
            other => explain(other, src),
        })?;
    let x_final = *traj.x1.last().expect("at least two samples");
    let fourier = a.shape == Shape::Fourier;
    let result = WaveResult {
        command: "wave",
        shape: a.shape,
        amplitude: a.amplitude,
        speed: a.speed,
        length: a.length,
        wavelength,
        p: a.p,
        xi: a.xi,
        mean: fourier.then_some(a.mean),
        cos: fourier.then(|| a.cos.clone()),
        sin: fourier.then(|| a.sin.clone()),
        mu: a.mu,
        force: a.force,
        t_end: a.t_end,
        period: traj.period,
        x_final,
        mean_velocity: traj.mean_velocity,
        displacement_per_period: traj.displacement_per_period,
        direction: direction(
            traj.mean_velocity,
            a.speed,
            a.amplitude.abs().max(1e-300) * a.speed.abs(),
        ),
        closed_form: closed(a, wavelength, friction)?,
    };
    let table = Table {
        header: columns(&["t", "x1", "x2", "velocity"]),
        rows: (0..traj.times.len())
            .map(|i| {
                vec![
                    traj.times[i],
                    traj.x1[i],
                    traj.x1[i] + traj.body_length[i],
                    traj.velocity[i],
                ]
            })
            .collect(),
    };
    Ok(Outcome {
        result,
        tables: vec![("trajectory.csv", table)],
        files: vec![],
        warnings: vec![],
    })
}

/// Checks what needs no computation — the options that apply to the shape, the limits on
/// `samples` and `t-end` — and returns the memory the trajectory needs.
pub fn needs(a: &WaveArgs, src: Option<&Source>) -> Result<Need> {
    use crate::limits::{PER_SAMPLE, WAVE_MAX_PERIODS, WAVE_MAX_SAMPLES};
    // options of another shape are an error, not silently ignored
    let misplaced: &[(&str, bool, &str)] = &[
        ("xi", a.xi.is_some(), "square"),
        ("mean", a.mean != 0.0, "fourier"),
        ("cos", !a.cos.is_empty(), "fourier"),
        ("sin", !a.sin.is_empty(), "fourier"),
    ];
    let shape = format!("{:?}", a.shape).to_lowercase();
    for &(key, given, only) in misplaced {
        if given && shape != only {
            return Err(Error::invalid(
                src,
                key,
                format!("{key} applies to shape = {only} only, not to shape = {shape}; drop {key}"),
            ));
        }
    }
    if a.shape == Shape::Fourier && a.amplitude != 0.0 {
        return Err(Error::invalid(
            src,
            "amplitude",
            "amplitude does not apply to shape = fourier (its strain is mean + Σ cos_k cos + sin_k sin); drop amplitude",
        ));
    }
    crate::limits::cap(
        &describe(src, "samples"),
        "samples",
        a.samples,
        WAVE_MAX_SAMPLES,
        "each sample is a quadrature of eq. (5), about 0.3 ms",
    )?;
    // t-end in wave periods λ/|c|, when both are numbers the library will accept
    let wavelength = a.wavelength.unwrap_or(a.length);
    features(a, wavelength, src)?;
    let periods = a.t_end * a.speed.abs() / wavelength;
    if a.t_end.is_finite() && wavelength > 0.0 && periods > WAVE_MAX_PERIODS {
        return Err(Error::invalid(
            src,
            "t-end",
            format!(
                "t-end = {} is {periods:.3e} wave periods λ/|c| = {}; the limit is {WAVE_MAX_PERIODS} periods (t-end ≤ {}): beyond it the rounding of the phase X − ct moves the field off the quadrature's partition of eq. (5). x1 is periodic plus a drift, so `displacement_per_period` and `mean_velocity` say what a longer run would",
                a.t_end,
                wavelength / a.speed.abs(),
                WAVE_MAX_PERIODS * wavelength / a.speed.abs()
            ),
        ));
    }
    Ok(Need::new().add(
        describe(src, "samples"),
        format!("samples = {}", a.samples),
        "the trajectory and its table",
        a.samples as f64 * PER_SAMPLE,
    ))
}

/// Refuses a field with more stationary points and jumps along the body than
/// [`WAVE_MAX_FEATURES`](crate::limits::WAVE_MAX_FEATURES), before the profile is built (a
/// Fourier profile's stationary points are searched on a grid of 64 points a harmonic).
fn features(a: &WaveArgs, wavelength: f64, src: Option<&Source>) -> Result<()> {
    use crate::limits::WAVE_MAX_FEATURES;
    let harmonics = match a.shape {
        Shape::Fourier => a.cos.len().max(a.sin.len()).max(1),
        Shape::Smooth | Shape::Square => 1,
    };
    // lengths the library will refuse anyway are left to its own message
    let waves = a.length / wavelength;
    if !(waves.is_finite() && waves > 0.0) {
        return Ok(());
    }
    let count = 2.0 * harmonics as f64 * (waves + 1.0);
    if count <= WAVE_MAX_FEATURES {
        return Ok(());
    }
    let (key, given) = if 4.0 * harmonics as f64 > WAVE_MAX_FEATURES {
        ("cos", format!("{harmonics} harmonics"))
    } else {
        (
            "wavelength",
            format!("wavelength = {wavelength} (L/λ = {waves:.4e} wavelengths along the body)"),
        )
    };
    Err(Error::invalid(
        src,
        key,
        format!(
            "with {given} the field has up to {count:.4e} stationary points and jumps along the body (2 a harmonic a wavelength: 2 · {harmonics} · (L/λ + 1)); the limit is {WAVE_MAX_FEATURES}: each ends a piece of the quadrature of eq. (5), and the work grows faster than their number (about 4 minutes at 64 harmonics with λ = L; see --help)"
        ),
    ))
}

/// `prograde` when the body moves with the wave, `retrograde` against it, `none` when the
/// mean velocity is zero to rounding.
pub fn direction(v: f64, wave_speed: f64, scale: f64) -> Direction {
    if v.abs() <= 1e-12 * scale {
        Direction::Still
    } else if v * wave_speed > 0.0 {
        Direction::Prograde
    } else {
        Direction::Retrograde
    }
}

/// The closed forms of section 3.1 where they apply (λ = L, c > 0, no force).
fn closed(a: &WaveArgs, wavelength: f64, friction: PModel) -> Result<Option<ClosedForm>> {
    if wavelength != a.length || a.speed <= 0.0 || a.force != 0.0 {
        return Ok(None);
    }
    let (x, v) = match a.shape {
        Shape::Smooth => {
            match (
                closed_form::smooth_wave_x1(a.amplitude, a.speed, a.length, friction, a.t_end),
                closed_form::smooth_wave_mean_velocity(a.amplitude, a.speed, friction),
            ) {
                (Ok(x), Ok(v)) => (x, v),
                _ => return Ok(None), // series too long for this (ε₀, p): no closed form value
            }
        }
        Shape::Square => {
            let xi = a.xi.unwrap_or(f64::NAN);
            (
                closed_form::square_wave_x1(a.amplitude, xi, a.speed, a.length, friction, a.t_end)?,
                closed_form::square_wave_mean_velocity(
                    a.amplitude,
                    xi,
                    a.speed,
                    a.length,
                    friction,
                )?,
            )
        }
        Shape::Fourier => return Ok(None),
    };
    Ok(Some(ClosedForm {
        x_final: x,
        mean_velocity: v,
    }))
}
