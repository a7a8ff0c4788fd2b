"""peristalsis: locomotion of crawling, metameric robots under the p-friction law.

Python bindings of the ``peristalsis`` Rust library (Agostinelli, Alouges & DeSimone 2018,
*Peristaltic Waves as Optimal Gaits in Metameric Bio-Inspired Robots*). One function per
command of the ``peristalsis`` command line, with the same keyword arguments (``_`` for ``-``),
defaults, checks and numbers, bit for bit:

    wave, simulate, gait, fang, optimize, load_curve   one computation → a result object
    run(path_or_dict)                                  a scenario (TOML file or dict)
    sweep(path_or_dict)                                a grid of computations → a DataFrame
    v_matrix, g_matrix, dissipation_matrix, velocity_coefficients   the building blocks

Friction: f = −μ (1+ε)^(−p) v. ``p`` is a number ≥ 0 or ``math.inf`` / ``"inf"`` (free slip /
perfect grip). Units: lengths in the unit of ``length`` (of one segment, or of the body for
``wave``), times in the unit of ``period`` (``t_end`` for ``wave``), phases in radians,
forces in the unit of μ·length²/time; strains are dimensionless.

Errors raise :class:`peristalsis.Error` (a ``ValueError``) with the library's message.
Computations release the GIL (threads run in parallel) and stop on Ctrl-C.

>>> import peristalsis
>>> g = peristalsis.gait(segments=15, length=1.0, p=100, w=1.0)
>>> g.moduli.shape
(15,)
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
import warnings as _warnings
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _native
from ._native import Error, PeristalsisWarning
from ._results import (
    FangResult,
    GaitResult,
    LoadCurveResult,
    OptimizeResult,
    Record,
    Result,
    SimulateResult,
    WaveResult,
    result as _result,
)

__version__: str = _native.__version__

__all__ = [
    "Error",
    "PeristalsisWarning",
    "wave",
    "simulate",
    "gait",
    "fang",
    "optimize",
    "load_curve",
    "run",
    "sweep",
    "v_matrix",
    "g_matrix",
    "dissipation_matrix",
    "velocity_coefficients",
    "Result",
    "Record",
    "WaveResult",
    "SimulateResult",
    "GaitResult",
    "FangResult",
    "OptimizeResult",
    "LoadCurveResult",
]

P = Union[float, int, str]
"""A friction exponent: a number ≥ 0, ``math.inf`` or ``"inf"``."""
PathLike = Union[str, "os.PathLike[str]"]
FloatArray = npt.NDArray[np.float64]


def _warn(output: _native.Output) -> None:
    for w in output.warnings:
        _warnings.warn(w, PeristalsisWarning, stacklevel=3)


def _finish(output: _native.Output) -> Any:
    if output.warnings:
        _warn(output)
    return _result(output)


# Each command function below is `out = _native.compute(name, locals())` (the extension reads
# `tables` and `out` from the same dict) and the result class around it, written out in place:
# a call from Python then costs a few µs over the computation (benches/README.md).


def wave(
    *,
    shape: str,
    speed: float,
    length: float,
    p: P,
    t_end: float,
    amplitude: float = 0.0,
    wavelength: Optional[float] = None,
    xi: Optional[float] = None,
    mean: float = 0.0,
    cos: Optional[Sequence[float]] = None,
    sin: Optional[Sequence[float]] = None,
    mu: float = 1.0,
    force: float = 0.0,
    samples: int = 401,
    out: Optional[PathLike] = None,
    tables: Optional[bool] = None,
) -> WaveResult:
    """The continuous crawler under a travelling strain wave (§2.1, eq. 5; §3.1).

    ``peristalsis wave``. Lengths in the unit of ``length``, times in the unit of ``t_end``,
    speeds in length/time; strains dimensionless.

    Parameters
    ----------
    shape : {"smooth", "square", "fourier"}
        ε = E0 cos(2π(X − ct)/λ) (eq. 26); ε = ±E0 on parts ξ and λ − ξ of each wavelength
        (eq. 27); or a Fourier profile ``mean + Σ cos_k cos(…) + sin_k sin(…)``.
    speed : float
        Wave speed c (length/time; the wave travels to the right for c > 0).
    length : float
        Reference length L of the body.
    p : float or "inf"
        Friction exponent p ≥ 0, or ``math.inf`` / ``"inf"``.
    t_end : float
        Final time; at most 100 wave periods λ/|c|.
    amplitude : float, default 0
        Strain amplitude E0 (δ for the square wave); not for ``fourier``.
    wavelength : float, optional
        Wavelength λ (length) [default: L, as in the paper].
    xi : float, optional
        Square wave only: length ξ of the extended part of each wavelength.
    mean, cos, sin : float, sequences of float
        Fourier profile only: mean strain and the cosine / sine coefficients.
    mu : float, default 1
        Friction coefficient μ > 0 (matters only with a force).
    force : float, default 0
        Constant external force F_e (unit μ·length²/time).
    samples : int, default 401
        Trajectory samples in [0, t_end] (at most 10⁶; each is a quadrature of eq. 5).
    out : path, optional
        Also write ``trajectory.csv`` and ``summary.json`` there (as ``--out``).
    tables : bool, optional
        Compute ``result.tables`` [default: True].

    Returns
    -------
    WaveResult
        ``mean_velocity``, ``displacement_per_period``, ``x_final``, … and
        ``tables["trajectory"]`` (t, x1, x2, velocity).
    """
    out = _native.compute("wave", locals())
    if out.warnings:
        _warn(out)
    return WaveResult(out)


def simulate(
    *,
    period: float,
    periods: int,
    length: Optional[float] = None,
    p: Optional[P] = None,
    lengths: Optional[Sequence[float]] = None,
    mus: Optional[Sequence[float]] = None,
    ps: Optional[Sequence[P]] = None,
    passive: Optional[Sequence[int]] = None,
    segments: Optional[int] = None,
    amplitude: Optional[float] = None,
    phase_step: Optional[float] = None,
    amplitudes: Optional[Sequence[float]] = None,
    phases: Optional[Sequence[float]] = None,
    means: Optional[Sequence[float]] = None,
    force: float = 0.0,
    mu: float = 1.0,
    gait_csv: Optional[PathLike] = None,
    interpolation: Optional[str] = None,
    rtol: float = 1e-10,
    samples_per_period: int = 100,
    nodes: bool = False,
    out: Optional[PathLike] = None,
    tables: Optional[bool] = None,
) -> SimulateResult:
    """The N-segment crawler driven by a strain history (§2.2, eqs. 11–12).

    ``peristalsis simulate``. Lengths in the unit of ``length`` (one segment), times in the
    unit of ``period``, phases in radians, forces in the unit of μ·length²/time.

    The strains are one of: IPD peristalsis ε_n = ρ sin(2πt/T + nΔφ) (``amplitude``,
    ``phase_step``, ``segments``); per-segment harmonics ε_n = m_n + A_n sin(2πt/T + φ_n)
    (``amplitudes``, ``phases``, ``means``: what ``gait`` returns as ``moduli`` and
    ``phases``); or a strain log (``gait_csv``: columns t, eps_1..eps_N).

    Parameters
    ----------
    length : float
        Reference length L of one segment (or ``lengths``).
    p : float or "inf"
        Friction exponent p ≥ 0, or ``math.inf`` / ``"inf"`` (N ≤ 10000 there; or ``ps``).
    lengths : sequence of float (N,) or one value, optional
        Heterogeneous body (issue 20): the reference length L_n of each segment (lists or
        NumPy arrays; one value means every segment); instead of ``length``.
    mus : sequence of float (N,) or one value, optional
        Heterogeneous body: the friction coefficient μ_n > 0 of each segment [default: ``mu`` on every segment].
    ps : sequence of float or "inf" (N,) or one value, optional
        Heterogeneous body: the friction exponent p_n of each segment; instead of ``p``.
    passive : sequence of int, optional
        Heterogeneous body: passive segments (numbers 1..N), whose strain is identically 0 (``amplitude`` drives the actuated segments only; a nonzero
        ``amplitudes`` entry on a passive segment is refused).
    period : float
        Period T of the gait (for ``gait_csv``: of the log); at least 1e-9.
    periods : int
        Number of periods K to simulate.
    segments : int, optional
        Number of segments N [inferred from ``gait_csv`` or ``amplitudes``].
    amplitude, phase_step : float, optional
        IPD peristalsis: amplitude ρ and phase step Δφ (radians).
    amplitudes, phases, means : sequences of float (N,), optional
        Per-segment harmonics: A_n, φ_n (radians) and m_n [default: all 0].
    force : float, default 0
        Constant external force F_e.
    mu : float, default 1
        Friction coefficient μ > 0 (matters only with a force).
    gait_csv : path, optional
        Strain log, interpolated periodically with period ``period``.
    interpolation : {"linear", "cubic"}, optional
        Of the strain log [default: cubic].
    rtol : float, default 1e-10
        Relative tolerance of the ODE integrator.
    samples_per_period : int, default 100
        Trajectory samples per period.
    nodes : bool, default False
        Also compute ``result.tables["nodes"]`` (nodes.csv with ``out``): every node's
        position x0..xN at the trajectory's times, x_k = x0 + L·Σ_{n≤k}(1 + ε_n) (eq. 9);
        needs the tables.
    out : path, optional
        Also write ``trajectory.csv`` and ``summary.json`` there.
    tables : bool, optional
        Compute ``result.tables["trajectory"]`` (t, x0, xN; K·samples_per_period + 1 rows)
        [default: True; False skips the trajectory, as the command line does without
        ``--out``].

    Returns
    -------
    SimulateResult
        ``displacement``, ``displacement_per_period``, ``mean_velocity``, … and
        ``tables["trajectory"]``.
    """
    out = _native.compute("simulate", locals())
    if out.warnings:
        _warn(out)
    return SimulateResult(out)


def gait(
    *,
    segments: int,
    w: float,
    length: Optional[float] = None,
    p: Optional[P] = None,
    lengths: Optional[Sequence[float]] = None,
    mus: Optional[Sequence[float]] = None,
    ps: Optional[Sequence[P]] = None,
    passive: Optional[Sequence[int]] = None,
    a: str = "zero",
    b: str = "dissipation",
    period: float = 1.0,
    cost: float = 1.0,
    direction: str = "right",
    periodic: bool = False,
    solver: str = "auto",
    band: Optional[int] = None,
    summary: bool = False,
    field_samples: int = 50,
    samples_per_period: Optional[int] = None,
    out: Optional[PathLike] = None,
    tables: Optional[bool] = None,
) -> GaitResult:
    """The optimal gait in the small-deformation regime (§2.2 and §3.2, eqs. 20–25).

    ``peristalsis gait``. Maximises the displacement per period at the cost
    ∫(Aε·ε + Bε̇·ε̇) dt = c: ε_n(t) = ρ_n sin(2πk t/T + ϑ_n) from the top eigenvector of
    (iV, B). Lengths in the unit of ``length``, times in the unit of ``period``, phases in
    radians; strains dimensionless.

    Parameters
    ----------
    segments : int
        Number of segments N ≥ 2 (the structured solver takes any N).
    length : float
        Reference length L of one segment (or ``lengths``).
    p : float
        Friction exponent p ≥ 0, p ≠ 1, finite (V is proportional to p − 1; or ``ps``).
    lengths : sequence of float (N,) or one value, optional
        Heterogeneous body (issue 20): the reference length L_n of each segment (lists or
        NumPy arrays; one value means every segment); instead of ``length``.
    mus : sequence of float (N,) or one value, optional
        Heterogeneous body: the friction coefficient μ_n > 0 of each segment [default: 1 on every segment].
    ps : sequence of float or "inf" (N,) or one value, optional
        Heterogeneous body: the friction exponent p_n of each segment; instead of ``p``.
    passive : sequence of int, optional
        Heterogeneous body: passive segments (numbers 1..N), whose strain is identically 0 (the gait of
        the actuated segments; dense solver, N ≤ 5000; not with ``periodic``).
    w : float
        Weight w of the control cost in G = D(0) + wI (unit of D: μ·length³).
    a : {"zero", "identity", "dissipation"}, default "zero"
        Cost matrix A of the strain term ∫ Aε·ε.
    b : {"zero", "identity", "dissipation"}, default "dissipation"
        Cost matrix B of the rate term ∫ Bε̇·ε̇ (dissipation: G).
    period : float, default 1
        Period T of the gait.
    cost : float, default 1
        Cost c per period (eq. 17).
    direction : {"right", "left"}, default "right"
        Direction of motion of the reported gait.
    periodic : bool, default False
        The periodic (infinite) crawler: Σε_n = 0, circulant u-matrices, exact peristalsis.
    solver : {"auto", "dense", "structured"}, default "auto"
        Dense (O(N³), N ≤ 5000), structured (O(N log N)) or auto (structured from N ≥ 27).
    band : int, optional
        Also report the K best gaits and the gap after them (``result.band``).
    summary : bool, default False
        Leave the per-segment arrays out (``moduli``, ``phases``, ``phase_steps``,
        ``ipd.relative_errors``); and the tables unless ``tables=True``.
    field_samples : int, default 50
        Time samples per period of ``tables["field"]``.
    samples_per_period : int, optional
        Another name for ``field_samples`` (``simulate``'s name for samples per period, as
        ``--samples-per-period`` on the command line); give one of the two.
    out : path, optional
        Also write gait.csv, field.csv, harmonics.toml, strain_log.csv, coefficients.json and
        summary.json there (the forms ``simulate`` and ``load_curve`` read).
    tables : bool, optional
        Compute ``result.tables`` (gait, field, strain_log, band) [default: False: they
        repeat the arrays above].

    Returns
    -------
    GaitResult
        ``eigenvalue``, ``harmonic``, ``moduli`` (N,), ``phases`` (N,), ``phase_steps``
        (N − 1,), ``ipd``, ``displacement_per_period``, ….
    """
    out = _native.compute("gait", locals())
    if out.warnings:
        _warn(out)
    return GaitResult(out)


def fang(
    *,
    segments: int,
    length: float,
    p: P,
    amplitude: float,
    period: float,
    starts: int = 8,
    seed: int = 0,
    out: Optional[PathLike] = None,
    tables: Optional[bool] = None,
) -> FangResult:
    """Harmonic gaits of Fang et al. (2015) against the eigen gait (§4.1, Figure 11).

    ``peristalsis fang``. ε_n = a sin(2πt/T + η_n) with the phases η_n optimised from random
    starts, compared with the eigen gait at the same cost. Lengths in the unit of ``length``,
    times in the unit of ``period``, phases in radians, speeds in length/time.

    Parameters
    ----------
    segments : int
        Number of segments N, 2 ≤ N ≤ 1000 (each start is O(N³)).
    length : float
        Reference length L of one segment.
    p : float
        Friction exponent p ≥ 0, p ≠ 1, finite.
    amplitude : float
        Strain amplitude a, 0 < a < 1.
    period : float
        Period T.
    starts : int, default 8
        Random starts of the phase optimiser (in parallel; at most 10000).
    seed : int, default 0
        Seed of the starts.
    out : path, optional
        Also write phases.csv and summary.json there.
    tables : bool, optional
        Compute ``result.tables["phases"]`` [default: False: it repeats the arrays above].

    Returns
    -------
    FangResult
        ``fang_speed``, ``eigen_speed``, ``gain``, ``fang_phases`` (N,), ….
    """
    out = _native.compute("fang", locals())
    if out.warnings:
        _warn(out)
    return FangResult(out)


def optimize(
    *,
    segments: int,
    length: Optional[float] = None,
    p: Optional[P] = None,
    w: float,
    cost: float,
    harmonics: int,
    period: float = 1.0,
    force: float = 0.0,
    mu: float = 1.0,
    margin: float = 0.1,
    tolerance: float = 1e-10,
    max_iterations: int = 100,
    lengths: Optional[Sequence[float]] = None,
    mus: Optional[Sequence[float]] = None,
    ps: Optional[Sequence[P]] = None,
    passive: Optional[Sequence[int]] = None,
    out: Optional[PathLike] = None,
    tables: Optional[bool] = None,
) -> OptimizeResult:
    """The optimal gait at large deformations (problem 29), optionally under a load.

    ``peristalsis optimize``. K harmonics per segment
    ε_n = Σ_k a_nk cos(2πkt/T) + b_nk sin(2πkt/T), the exact cost (28)
    c = ∫ ε̇·(D(ε) + wI) ε̇ dt, 1 + ε ≥ margin. Lengths in the unit of ``length``, times in
    the unit of ``period``, forces in the unit of μ·length²/time.

    Parameters
    ----------
    segments : int
        Number of segments N ≥ 2, with N·harmonics ≤ 1000.
    length : float, optional
        Reference length L of one segment (or ``lengths``).
    p : float, optional
        Friction exponent p ≥ 0, p ≠ 1, finite (or ``ps``).
    w : float
        Weight w ≥ 0 of the control cost in G(ε) = D(ε) + wI.
    cost : float
        Exact nonlinear cost c per period (eq. 28).
    harmonics : int
        Harmonics K ≥ 1 per segment.
    period : float, default 1
        Period T of the gait.
    force : float, default 0
        Constant external force F_e (negative: a load dragged behind a crawler moving right).
    mu : float, default 1
        Friction coefficient μ > 0: alone it matters only with a force; for a body the cost
        is the friction power in units of μ (the coefficients ``mus`` enter it as μ_n/μ).
    margin : float, default 0.1
        Admissibility margin m, 0 < m < 1: the gait keeps 1 + ε ≥ m.
    tolerance : float, default 1e-10
        Relative projected gradient at which the optimizer has converged.
    max_iterations : int, default 100
        Newton iterations per continuation stage (at most 10000).
    lengths, mus, ps, passive : optional
        A heterogeneous body (issue 20), as for ``gait``: per-segment lengths L_n, friction
        coefficients μ_n (default ``mu`` on every segment) and exponents p_n (each N values or
        one), and passive segments (numbers 1..N) whose strain is identically 0.
    out : path, optional
        Also write coefficients.csv and summary.json there (``summary.json`` is what
        ``load_curve(coefficients_json=...)`` reads).
    tables : bool, optional
        Compute ``result.tables["coefficients"]`` [default: False: it repeats
        ``coefficients``].

    Returns
    -------
    OptimizeResult
        ``displacement_per_period``, ``gain``, ``coefficients``, ``moduli`` (N,), ….
    """
    out = _native.compute("optimize", locals())
    if out.warnings:
        _warn(out)
    return OptimizeResult(out)


def load_curve(
    *,
    length: Optional[float] = None,
    p: Optional[P] = None,
    segments: Optional[int] = None,
    amplitude: Optional[float] = None,
    phase_step: Optional[float] = None,
    period: Optional[float] = None,
    gait_csv: Optional[PathLike] = None,
    interpolation: Optional[str] = None,
    coefficients_json: Optional[PathLike] = None,
    eigen_gait: bool = False,
    mu: float = 1.0,
    force_min: Optional[float] = None,
    force_max: Optional[float] = None,
    points: int = 21,
    lengths: Optional[Sequence[float]] = None,
    mus: Optional[Sequence[float]] = None,
    ps: Optional[Sequence[P]] = None,
    passive: Optional[Sequence[int]] = None,
    out: Optional[PathLike] = None,
    tables: Optional[bool] = None,
) -> LoadCurveResult:
    """Displacement per period against a constant external force, and the stall force.

    ``peristalsis load-curve``. For IPD peristalsis (``amplitude``, ``phase_step``,
    ``segments``), a strain log (``gait_csv``) or Fourier coefficients (``coefficients_json``:
    the summary.json of ``optimize``, or ``gait(out=...)``'s coefficients.json). Δx0(F) is
    exactly affine in F (eq. 12). Lengths in the unit of ``length``, times in the unit of
    ``period``, forces in the unit of μ·length²/time.

    Parameters
    ----------
    length : float, optional
        Reference length L of one segment (or ``lengths``).
    p : float or "inf", optional
        Friction exponent p ≥ 0, or ``math.inf`` / ``"inf"`` (or ``ps``).
    segments : int, optional
        Number of segments N [inferred from ``gait_csv`` or ``coefficients_json``].
    amplitude, phase_step : float, optional
        IPD peristalsis ρ sin(2πt/T + nΔφ): amplitude and phase step (radians).
    period : float, optional
        Period T [default with ``coefficients_json``: the file's ``period``].
    gait_csv : path, optional
        Strain log (CSV: t, eps_1..eps_N), interpolated periodically with ``period``.
    interpolation : {"linear", "cubic"}, optional
        Of the strain log [default: cubic].
    coefficients_json : path, optional
        A gait as Fourier coefficients.
    eigen_gait : bool, default False
        With ``coefficients_json``: use the file's rescaled eigen gait instead of the optimum.
    mu : float, default 1
        Friction coefficient μ > 0.
    force_min, force_max : float, optional
        The range of forces [default: covering 0 and 1.25 × the stall force].
    points : int, default 21
        Forces on the curve (equispaced, ≥ 2).
    lengths, mus, ps, passive : optional
        A heterogeneous body (issue 20), as for ``simulate``: per-segment lengths, friction
        coefficients (default ``mu``), exponents, passive segments (the IPD gait drives the
        actuated ones; a coefficients file must have been computed for the same body).
    out : path, optional
        Also write load_curve.csv and summary.json there.
    tables : bool, optional
        Compute ``result.tables["load_curve"]`` [default: False: it repeats ``forces`` and
        ``displacements_per_period``].

    Returns
    -------
    LoadCurveResult
        ``free_displacement``, ``compliance``, ``stall_force``, ``forces`` (points,),
        ``displacements_per_period`` (points,), ….
    """
    out = _native.compute("load-curve", locals())
    if out.warnings:
        _warn(out)
    return LoadCurveResult(out)


# The extension leaves out the arguments that are the signature's default objects (serde's
# defaults are the same values: tests/test_api.py checks them), which saves most of a call's
# conversion.
for _f, _name in ((wave, "wave"), (simulate, "simulate"), (gait, "gait"), (fang, "fang"),
                  (optimize, "optimize"), (load_curve, "load-curve")):
    _native.register_defaults(_name, _f.__kwdefaults__)
del _f, _name


def run(
    scenario: Union[PathLike, Dict[str, Any]],
    *,
    tables: Optional[bool] = None,
    out: Optional[PathLike] = None,
) -> Result:
    """Runs a scenario: a TOML file of ``peristalsis run`` or a dict of the same keys.

    ``command`` names the computation (``"wave"``, ``"simulate"``, ``"gait"``, ``"fang"``,
    ``"optimize"`` or ``"load-curve"``); the other keys are its options (TOML spelling
    ``phase-step`` or Python's ``phase_step``). A file's errors name its line and key, and
    relative paths in it are resolved against its directory (a dict's against the working
    directory). A scenario's ``out`` key is honoured; ``out=`` overrides it.

    Returns the command's result object (e.g. :class:`GaitResult`).
    """
    return _finish(_native.run(scenario, tables, None if out is None else os.fspath(out)))


class _Meter:
    """``progress=True``: one line on stderr, redrawn at most twice a second."""

    def __init__(self) -> None:
        self.last = 0.0
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if total and (now - self.last >= 0.5 or done >= total):
            self.last = now
            sys.stderr.write(f"\rsweep: {done}/{total} points ({100 * done // total}%)")
            sys.stderr.flush()
            self.drawn = True

    def close(self) -> None:
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()


def sweep(
    scenario: Union[PathLike, Dict[str, Any]],
    threads: Optional[int] = None,
    progress: Union[bool, Callable[[int, int], Any]] = False,
    *,
    out: Optional[PathLike] = None,
    resume: bool = False,
    shard: Optional[str] = None,
) -> Any:
    """Runs a computation over a grid of its options, as ``peristalsis sweep`` does.

    ``scenario`` is a sweep file (a scenario with a ``[grid]`` table and an optional
    ``[sweep]`` table) or a dict of the same shape (``{"command": "gait", ..., "grid":
    {"segments": {"range": [3, 50]}, "w": [0.1, 1.0]}}``). The points run in parallel on
    ``threads`` threads [default: one per core], checkpointed; the numbers are those of
    ``peristalsis sweep``, byte for byte, at any thread count. Ctrl-C stops the sweep between
    points (KeyboardInterrupt within about 50 ms of the points in flight finishing); with
    ``out`` the checkpoint keeps what was done and ``resume=True`` finishes it.

    Parameters
    ----------
    scenario : path or dict
        The sweep.
    threads : int, optional
        Worker threads [default: one per core].
    progress : bool or callable, default False
        True: a progress line on stderr; a callable: called as ``progress(done, total)``
        from the calling thread about every 50 ms while the sweep runs.
    out : path, optional
        Output directory (sweep.csv, manifest.json, checkpoint.jsonl, sweep.toml), kept
        [default: a temporary directory, removed afterwards].
    resume : bool, default False
        Finish an interrupted sweep in ``out``.
    shard : str, optional
        ``"K/M"``: only the points whose index is K modulo M.

    Returns
    -------
    pandas.DataFrame or dict of numpy arrays
        The CSV's columns in order, typed as ``pandas.read_csv`` types them (int64, float64,
        bool, text; empty cells of failed points as NaN); a dict of arrays when pandas is
        not installed. Failed points (their message in the ``error`` column) also raise a
        :class:`PeristalsisWarning`.
    """
    meter: Optional[_Meter] = None
    callback: Optional[Callable[[int, int], Any]]
    if progress is True:
        meter = _Meter()
        callback = meter
    elif callable(progress):
        callback = progress
    else:
        callback = None
    if resume and out is None:
        raise Error("sweep: resume=True needs the directory of the interrupted sweep (out=...)")
    scratch = tempfile.TemporaryDirectory(prefix="peristalsis-sweep-") if out is None else None
    try:
        target = os.path.join(scratch.name, "sweep") if scratch else os.fspath(out)  # type: ignore[arg-type]
        if not isinstance(scenario, dict):
            scenario = os.fspath(scenario)
        columns, failed, points = _native.sweep(
            scenario, target, threads, resume, shard, callback
        )
    finally:
        if meter is not None:
            meter.close()
        if scratch is not None:
            scratch.cleanup()
    if failed:
        _warnings.warn(
            f"{len(failed)} of {points} points failed (their messages are in the `error` "
            f"column); the first, {failed[0]}",
            PeristalsisWarning,
            stacklevel=2,
        )
    try:
        import pandas as pd
    except ImportError:
        return {
            name: col if isinstance(col, np.ndarray) else np.array(col, dtype=object)
            for name, col in columns
        }
    return pd.DataFrame({name: col for name, col in columns})


def v_matrix(n: int, length: float, p: P) -> FloatArray:
    """V = skw(∂v/∂ε at ε = 0), the (N, N) float64 matrix of the displacement functional
    (Appendix A): V_ij = L(p − 1)(N + i − j)/(2N²) for i < j (1-based), V_ji = −V_ij.

    ``n``: segments N ≥ 2; ``length``: L of one segment; ``p``: finite friction exponent.
    Entries in the unit of ``length``."""
    return _native.v_matrix(n, length, p)


def g_matrix(n: int, length: float, w: float) -> FloatArray:
    """G = D(0) + wI, the (N, N) float64 cost matrix of section 3.2 (closed form):
    G_ij = L³/(4N)(2i − 1)(2(N − j) + 1) for i < j (1-based),
    G_ii = L³/(12N)[4N(3i − 2) − 3(2i − 1)²] + w.

    ``n``: segments N ≥ 2; ``length``: L; ``w``: finite weight. Entries in length³ (times μ)."""
    return _native.g_matrix(n, length, w)


def dissipation_matrix(eps: npt.ArrayLike, length: float, p: P) -> FloatArray:
    """The exact dissipation matrix D(ε) (N, N) float64 of an admissible strain vector
    ``eps`` (N,), 1 + ε > 0: the friction power is μ ε̇·D(ε)ε̇ (Appendix C; D(0) + wI = G).

    ``length``: L of one segment; ``p``: finite friction exponent ≥ 0 (the weights
    (1+ε)^(1−p) have no finite p = ∞ limit). Entries in length³ (the matrix is divided by μ)."""
    return _native.dissipation_matrix(np.ascontiguousarray(eps, dtype=np.float64), length, p)


def velocity_coefficients(
    eps: npt.ArrayLike, length: float, p: P, mu: float = 1.0
) -> Tuple[FloatArray, float]:
    """The coefficients of eq. (11), ẋ0 = v(ε)·ε̇ + q(ε) F_e, at the strains ``eps`` (N,):
    returns ``(v, q)``, v a (N,) float64 array (unit: length), q a float (unit:
    time/(μ·length²); 0 at p = ∞, where the gripping segments hold any finite force).

    ``length``: L of one segment; ``p``: friction exponent (``math.inf`` allowed);
    ``mu``: friction coefficient μ > 0."""
    return _native.velocity_coefficients(
        np.ascontiguousarray(eps, dtype=np.float64), length, p, mu
    )
