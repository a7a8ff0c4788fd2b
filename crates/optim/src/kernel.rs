//! The choice of vectorised kernel: one dispatcher for every loop of the structured solver
//! ([`crate::structured`], [`crate::gait`]) that is written for several instruction sets, and
//! for the FFTs of the crate (rustfft, which makes its own run-time choice).
//!
//! **Kernels.** [`Kernel::Portable`] is the baseline build (SSE2 on x86-64) with rustfft's
//! scalar planner (`FftPlannerScalar`), so that path uses no run-time SIMD at all;
//! [`Kernel::Avx2`] runs the AVX2 count kernel (the portable kernel's IEEE operations on the
//! same lanes: the same bits) and rustfft's AVX planner (`FftPlannerAvx`, which needs AVX and
//! FMA); [`Kernel::Avx512`] runs the AVX-512 count kernel (a Newton reciprocal and fused
//! multiply-adds: within a few ulps of the others), the loops compiled for AVX-512F, and the AVX
//! FFT planner (rustfft has no AVX-512 planner). The other loops use no fused multiply-add, so
//! they give the same bits on every kernel; the count kernel and the FFT do not, which is why
//! the suite solves its problems with each kernel (tests against stated error bounds, never
//! against one CPU's bits).
//!
//! **Choosing one.** By default (*auto*) the loops take the best kernel the CPU has
//! ([`Kernel::auto`]: AVX-512F, else AVX2, else portable) and the FFT rustfft's own run-time
//! choice (`FftPlanner`: AVX with FMA, else SSE4.1, else scalar) — what the solver did before
//! the dispatcher existed, to the bit. On a CPU with AVX2 and FMA, auto is the forced kernel
//! [`Kernel::auto`] names. A kernel is forced, in order of precedence:
//! - for one pencil, by [`StructuredPencil::with_kernel`](crate::StructuredPencil::with_kernel);
//! - for everything one closure does on the calling thread (gaits, bands, pencils built
//!   inside), by [`with_kernel`] (a scoped thread-local override: tests run in parallel
//!   threads and must not touch the process environment);
//! - for the process, by the environment variable [`KERNEL_ENV`] (`PERISTALSIS_KERNEL` =
//!   `auto`, `portable`, `avx2` or `avx512`, case-insensitive; read once, at the first solve).
//!
//! Forcing a kernel the CPU cannot run is an error ([`OptimError::UnsupportedKernel`]), as is
//! an unknown name in the variable ([`OptimError::UnknownKernel`]); nothing runs an instruction
//! the CPU lacks. The solvers report a bad variable when they start
//! ([`StructuredPencil::new`](crate::StructuredPencil::new), [`GaitProblem`](crate::GaitProblem)
//! solves, [`periodic`](crate::periodic) mode eigenvalues); [`crate::ipd_fit_amplitudes`],
//! which cannot fail, then runs auto.

use crate::OptimError;
use rustfft::{Fft, FftPlanner, FftPlannerAvx, FftPlannerScalar};
use std::cell::Cell;
use std::sync::{Arc, OnceLock};

/// The environment variable that forces a kernel for the whole process: `auto` (or unset, or
/// empty), `portable`, `avx2`, `avx512`.
pub const KERNEL_ENV: &str = "PERISTALSIS_KERNEL";

/// A set of vectorised kernels (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// The baseline build and rustfft's scalar FFT: no run-time SIMD.
    Portable,
    /// AVX2 loops and rustfft's AVX FFT (needs AVX2 and FMA).
    Avx2,
    /// AVX-512F loops and rustfft's AVX FFT (needs AVX-512F, AVX2 and FMA).
    Avx512,
}

impl Kernel {
    /// Every kernel, in the order of their names in [`KERNEL_ENV`].
    pub const ALL: [Kernel; 3] = [Kernel::Portable, Kernel::Avx2, Kernel::Avx512];

    /// The name [`KERNEL_ENV`] takes.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }

    /// The instructions the kernel needs.
    fn needs(self) -> &'static str {
        match self {
            Kernel::Portable => "nothing beyond the baseline target",
            Kernel::Avx2 => "x86-64 with AVX2 and FMA",
            Kernel::Avx512 => "x86-64 with AVX-512F, AVX2 and FMA",
        }
    }

    /// Whether this CPU runs the kernel (run-time detection).
    pub fn is_supported(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The kernels this CPU runs.
    pub fn supported() -> Vec<Kernel> {
        Kernel::ALL
            .into_iter()
            .filter(|k| k.is_supported())
            .collect()
    }

    /// The loops the default (auto) choice runs: AVX-512 if the CPU has AVX-512F, else AVX2 if
    /// it has AVX2, else portable (the detection the solver made before the dispatcher).
    pub fn auto() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Kernel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Kernel::Avx2;
            }
        }
        Kernel::Portable
    }

    /// The kernel of a name (`portable`, `avx2`, `avx512`, case-insensitive, surrounding
    /// blanks ignored), `Ok(None)` for `auto` or an empty string.
    pub fn parse(name: &str) -> Result<Option<Kernel>, OptimError> {
        let t = name.trim().to_ascii_lowercase();
        if t.is_empty() || t == "auto" {
            return Ok(None);
        }
        Kernel::ALL
            .into_iter()
            .find(|k| k.name() == t)
            .map(Some)
            .ok_or_else(|| OptimError::UnknownKernel {
                given: name.to_string(),
            })
    }

    /// `Ok(self)` if the CPU runs it, else the error naming who forced it (`by`).
    fn check(self, by: &'static str) -> Result<Kernel, OptimError> {
        if self.is_supported() {
            Ok(self)
        } else {
            Err(OptimError::UnsupportedKernel {
                kernel: self,
                by,
                needs: self.needs(),
                available: Kernel::supported()
                    .iter()
                    .map(|k| k.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
        }
    }
}

impl std::fmt::Display for Kernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

thread_local! {
    /// The kernel [`with_kernel`] forces on this thread (checked when set).
    static FORCED: Cell<Option<Kernel>> = const { Cell::new(None) };
}

/// [`KERNEL_ENV`], read and checked once.
fn from_env() -> Result<Option<Kernel>, OptimError> {
    static ENV: OnceLock<Result<Option<Kernel>, OptimError>> = OnceLock::new();
    ENV.get_or_init(|| match std::env::var(KERNEL_ENV) {
        Ok(v) => Kernel::parse(&v)?.map(|k| k.check(KERNEL_ENV)).transpose(),
        Err(std::env::VarError::NotPresent) => Ok(None),
        Err(std::env::VarError::NotUnicode(v)) => Err(OptimError::UnknownKernel {
            given: v.to_string_lossy().into_owned(),
        }),
    })
    .clone()
}

/// The kernel forced on this thread ([`with_kernel`]) or, failing that, by [`KERNEL_ENV`];
/// `Ok(None)` for auto. An unknown name or a kernel the CPU lacks in the variable is the error.
pub fn forced() -> Result<Option<Kernel>, OptimError> {
    match FORCED.get() {
        Some(k) => Ok(Some(k)),
        None => from_env(),
    }
}

/// Runs `f` with `kernel` forced on this thread (over [`KERNEL_ENV`]; the previous choice is
/// restored afterwards, also when `f` panics). Every solver `f` starts on this thread takes it;
/// a pencil keeps the kernel it was built with; threads `f` starts (rayon's) do not inherit
/// it. An error, and `f` does not run, if the CPU cannot run `kernel`.
pub fn with_kernel<R>(kernel: Kernel, f: impl FnOnce() -> R) -> Result<R, OptimError> {
    kernel.check("kernel::with_kernel")?;
    struct Restore(Option<Kernel>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.set(self.0);
        }
    }
    let _restore = Restore(FORCED.replace(Some(kernel)));
    Ok(f())
}

/// Which FFT planner runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FftKind {
    /// rustfft's run-time choice (`FftPlanner::new`).
    Auto,
    Scalar,
    Avx,
}

/// A resolved choice: the loops and the FFT. Only made for a kernel the CPU runs (the
/// constructors check), so the `unsafe` calls of the `target_feature` functions it selects are
/// sound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Dispatch {
    kernel: Kernel,
    fft: FftKind,
}

impl Dispatch {
    /// The default: [`Kernel::auto`]'s loops (their detection is the unsafe calls' guarantee)
    /// and rustfft's own FFT choice.
    pub(crate) fn auto() -> Dispatch {
        Dispatch {
            kernel: Kernel::auto(),
            fft: FftKind::Auto,
        }
    }

    /// `kernel` with its FFT (only for a kernel the CPU runs: checked by the callers).
    fn of(kernel: Kernel) -> Dispatch {
        Dispatch {
            kernel,
            fft: match kernel {
                Kernel::Portable => FftKind::Scalar,
                Kernel::Avx2 | Kernel::Avx512 => FftKind::Avx,
            },
        }
    }

    /// `kernel` forced (an error if the CPU cannot run it; `by` names who forced it).
    pub(crate) fn forced(kernel: Kernel, by: &'static str) -> Result<Dispatch, OptimError> {
        Ok(Dispatch::of(kernel.check(by)?))
    }

    /// The choice in effect on this thread ([`forced`], whose kernel was checked when it was
    /// set, else auto).
    pub(crate) fn current() -> Result<Dispatch, OptimError> {
        Ok(forced()?.map_or_else(Dispatch::auto, Dispatch::of))
    }

    /// The loops' kernel.
    pub(crate) fn kernel(self) -> Kernel {
        self.kernel
    }

    /// Whether the AVX-512 loops run (then the CPU has AVX-512F).
    #[inline]
    pub(crate) fn avx512(self) -> bool {
        self.kernel == Kernel::Avx512
    }

    /// Whether the AVX2 loops run (then the CPU has AVX2).
    #[inline]
    pub(crate) fn avx2(self) -> bool {
        self.kernel == Kernel::Avx2
    }

    pub(crate) fn fft(self) -> FftKind {
        self.fft
    }
}

/// An FFT planner of one [`FftKind`].
pub(crate) enum Planner {
    Auto(FftPlanner<f64>),
    Scalar(FftPlannerScalar<f64>),
    Avx(FftPlannerAvx<f64>),
}

impl Planner {
    /// A new planner of the kind `d` selects.
    pub(crate) fn new(d: Dispatch) -> Planner {
        match d.fft {
            FftKind::Auto => Planner::Auto(FftPlanner::new()),
            FftKind::Scalar => Planner::Scalar(FftPlannerScalar::new()),
            // a Dispatch with the AVX FFT is made only where Kernel::is_supported checked AVX2
            // and FMA, what FftPlannerAvx::new requires
            FftKind::Avx => match FftPlannerAvx::new() {
                Ok(p) => Planner::Avx(p),
                Err(()) => unreachable!("the AVX FFT was chosen for a CPU without AVX and FMA"),
            },
        }
    }

    /// The unnormalised inverse transform of length `len`.
    pub(crate) fn plan_inverse(&mut self, len: usize) -> Arc<dyn Fft<f64>> {
        match self {
            Planner::Auto(p) => p.plan_fft_inverse(len),
            Planner::Scalar(p) => p.plan_fft_inverse(len),
            Planner::Avx(p) => p.plan_fft_inverse(len),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_bad_names_are_errors() {
        for k in Kernel::ALL {
            assert_eq!(Kernel::parse(k.name()).unwrap(), Some(k));
            assert_eq!(Kernel::parse(&k.name().to_uppercase()).unwrap(), Some(k));
        }
        assert_eq!(Kernel::parse("auto").unwrap(), None);
        assert_eq!(Kernel::parse(" Auto ").unwrap(), None);
        assert_eq!(Kernel::parse("").unwrap(), None);
        let e = Kernel::parse("sse").unwrap_err();
        assert!(matches!(e, OptimError::UnknownKernel { .. }));
        let msg = e.to_string();
        assert!(
            msg.contains("\"sse\"") && msg.contains("portable, avx2, avx512"),
            "{msg}"
        );
    }

    /// Forcing a kernel the CPU lacks is an error before anything runs; one it has is in effect
    /// inside the closure only (also after a panic inside it).
    #[test]
    fn with_kernel_is_scoped_and_checked() {
        let before = forced();
        for k in Kernel::ALL {
            if k.is_supported() {
                let inside = with_kernel(k, || forced().unwrap()).unwrap();
                assert_eq!(inside, Some(k));
                assert_eq!(Dispatch::forced(k, "test").unwrap().kernel(), k);
            } else {
                let mut ran = false;
                let e = with_kernel(k, || ran = true).unwrap_err();
                assert!(!ran);
                let msg = e.to_string();
                assert!(msg.contains(k.name()) && msg.contains("this CPU"), "{msg}");
                assert!(Dispatch::forced(k, "test").is_err());
                eprintln!("{k}: not supported here ({msg})");
            }
            assert_eq!(forced(), before);
        }
        let caught = std::panic::catch_unwind(|| {
            with_kernel(Kernel::Portable, || panic!("inside")).unwrap();
        });
        assert!(caught.is_err());
        assert_eq!(forced(), before);
        // the portable kernel runs everywhere, with the scalar FFT
        let d = Dispatch::forced(Kernel::Portable, "test").unwrap();
        assert_eq!((d.kernel(), d.fft()), (Kernel::Portable, FftKind::Scalar));
    }
}
