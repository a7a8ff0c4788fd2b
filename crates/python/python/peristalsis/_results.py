"""Result objects: views of a command's JSON summary and CSV tables.

Every attribute is a field of the JSON that ``peristalsis <command> --format json`` prints,
under the same name, converted on its first access (a field nobody reads costs nothing). Numeric arrays are NumPy arrays (``float64``; ``int64`` where the JSON
holds integers), shaped as documented; nested JSON objects are :class:`Record` objects with the
same conversion; the friction exponent ``p`` is ``math.inf`` where the JSON writes ``"inf"``.
``to_dict()`` and ``to_json()`` give the JSON itself, exactly. Fields that a command writes
only in some cases (e.g. ``wavenumber`` for a periodic gait) are ``None`` when absent.
"""

from __future__ import annotations

from typing import Any, ClassVar, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _native

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

__all__ = [
    "Record",
    "Result",
    "WaveResult",
    "SimulateResult",
    "GaitResult",
    "FangResult",
    "OptimizeResult",
    "LoadCurveResult",
]


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, np.ndarray):
        return f"<array {v.dtype} {v.shape}>"
    if isinstance(v, Record):
        return "Record(...)"
    if isinstance(v, list):
        return f"<list of {len(v)}>"
    return repr(v)


class Record:
    """A nested JSON object (e.g. ``gait(...).ipd``): its fields as attributes, also reachable
    as ``record["name"]``; ``keys()`` lists them."""

    def __init__(self, fields: Dict[str, Any]) -> None:
        self.__dict__.update(fields)

    def keys(self) -> Tuple[str, ...]:
        return tuple(self.__dict__)

    def __getattr__(self, name: str) -> Any:
        # only reached for a name that is not a field
        if name.startswith("__"):
            raise AttributeError(name)
        raise AttributeError(f"no field {name!r}; the fields are {', '.join(self.__dict__)}")

    def __getitem__(self, key: str) -> Any:
        return self.__dict__[key]

    def __contains__(self, key: object) -> bool:
        return key in self.__dict__

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Record) or self.keys() != other.keys():
            return False
        return all(_same(self[k], other[k]) for k in self.keys())

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={_short(v)}" for k, v in self.__dict__.items())
        return f"Record({inner})"


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.dtype == b.dtype
            and np.array_equal(a, b)
        )
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return bool(a == b)


def _restore(cls: type, output: _native.Output) -> "Result":
    return cls(output)


class Result:
    """What a command computed. Attributes: the fields of its JSON (see the subclass).

    ``to_dict()``  the JSON as ``json.loads`` of ``peristalsis <command> --format json`` gives it
    ``to_json()``  that JSON text, byte for byte (what ``--out`` writes as ``summary.json``)
    ``tables``     the CSV tables ``--out`` writes, by file stem, each a dict of NumPy columns
                   (``pandas.DataFrame(result.tables["trajectory"])`` makes a frame)
    ``warnings``   what the command line would print as ``warning:`` lines

    Results compare equal when their JSON and tables are equal, and pickle exactly.
    """

    command: str
    _headline: ClassVar[Tuple[str, ...]] = ()

    def __init__(self, output: _native.Output) -> None:
        self.__dict__["_output"] = output

    def __getattr__(self, name: str) -> Any:
        # reached on the first access of a field: it is converted from the JSON then (a
        # field nobody reads costs nothing) and kept; a documented field the command did not
        # write this time is None; anything else is an AttributeError
        if name.startswith("_"):
            raise AttributeError(name)
        output = self.__dict__["_output"]
        if output.has(name):
            value = output.field(name, Record)
        elif any(name in getattr(c, "__annotations__", {}) for c in type(self).__mro__):
            value = None
        else:
            raise AttributeError(
                f"{type(self).__name__} has no field {name!r}; the fields are "
                + ", ".join(output.keys())
            )
        self.__dict__[name] = value
        return value

    @property
    def tables(self) -> Dict[str, Dict[str, np.ndarray]]:
        cached = self.__dict__.get("_tables")
        if cached is None:
            cached = self._output.tables()
            self.__dict__["_tables"] = cached
        return cached

    @property
    def warnings(self) -> Tuple[str, ...]:
        return tuple(self._output.warnings)

    def to_dict(self) -> Dict[str, Any]:
        return self._output.to_dict()

    def to_json(self) -> str:
        return self._output.to_json()

    def table_csv(self, name: str) -> Optional[str]:
        """The CSV text ``--out`` writes for table ``name`` (e.g. ``"trajectory"``)."""
        return self._output.table_csv(name)

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self._output == other._output  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self) -> Tuple[Any, ...]:
        return (_restore, (type(self), self._output))

    def __dir__(self) -> Any:
        return sorted((set(super().__dir__()) | set(self._output.keys())) - {"_output", "_tables"})

    def __repr__(self) -> str:
        shown = [k for k in self._headline if self._output.has(k)]
        inner = ", ".join(f"{k}={_short(getattr(self, k))}" for k in shown)
        rest = len(self._output.keys()) - len(shown)
        more = f", … {rest} more fields" if rest > 0 else ""
        return f"{type(self).__name__}({inner}{more})"


class WaveResult(Result):
    """``peristalsis.wave``: the continuous crawler under a travelling strain wave (§2.1, eq. 5).

    Lengths in the unit of ``length``, times in the unit of ``t_end``, speeds in length/time.

    Attributes
    ----------
    shape : str                 ``"smooth"``, ``"square"`` or ``"fourier"``
    amplitude, speed, length, wavelength, p, mu, force, t_end : float   the inputs
    xi : float or None          square wave: length of the extended part of a wavelength
    mean : float or None; cos, sin : float64 (K,) or None   Fourier profile coefficients
    period : float              wave period λ/|c|
    x_final : float             rear end x1 at ``t_end``
    mean_velocity : float       mean velocity of x1 over whole periods
    displacement_per_period : float   x1(t + T) − x1(t)
    direction : str             ``"prograde"`` (the body moves with the wave),
                                ``"retrograde"`` (against it) or ``"none"``
    closed_form : Record or None   the paper's closed form where one exists (§3.1)
    tables["trajectory"] : t, x1, x2 (front end), velocity (dx1/dt) — ``samples`` rows
    """

    _headline = ("shape", "p", "speed", "mean_velocity", "displacement_per_period")
    shape: str
    amplitude: float
    speed: float
    length: float
    wavelength: float
    p: float
    xi: Optional[float]
    mean: Optional[float]
    cos: Optional[FloatArray]
    sin: Optional[FloatArray]
    mu: float
    force: float
    t_end: float
    period: float
    x_final: float
    mean_velocity: float
    displacement_per_period: float
    direction: str
    closed_form: Optional[Record]


class SimulateResult(Result):
    """``peristalsis.simulate``: the N-segment crawler driven by a strain history (§2.2,
    eqs. 11–12).

    Lengths in the unit of ``length`` (one segment), times in the unit of ``period``, phases in
    radians, forces in the unit of μ·length²/time.

    Attributes
    ----------
    segments : int; length, p, period, force, mu, rtol : float; periods : int   the inputs
    lengths, mus, ps : float64 (segments,) or None (ps a list when it holds inf); passive :
                                int64 or None   a heterogeneous
                                body (then ``length`` is the mean length, ``p`` the largest
                                actuated exponent)
    amplitude, phase_step : float or None   IPD peristalsis ρ sin(2πt/T + nΔφ)
    wave_direction : str or None   ``"right"``, ``"left"`` or ``"standing"`` (IPD only)
    direction : str or None     ``"prograde"``, ``"retrograde"`` or ``"none"``: the motion
                                relative to the wave (IPD with a travelling wave only)
    amplitudes, phases : float64 (segments,) or None; means : float64 (segments,) or None
                                per-segment harmonics m_n + A_n sin(2πt/T + φ_n)
    gait_csv : str or None; interpolation : str or None   a strain log and its interpolation
    displacement : float        x0(K T) − x0(0) over the ``periods`` K
    displacement_per_period : float   by the ODE integrator (eq. 11)
    mean_velocity : float       displacement_per_period / period
    steps_per_period : int      integrator steps in one period
    quadrature_displacement_per_period : float   eq. (12) by quadrature, independently
    tables["trajectory"] : t, x0 (rear end), xN (front end) — periods·samples_per_period + 1 rows
    """

    _headline = ("segments", "p", "periods", "displacement_per_period", "mean_velocity")
    segments: int
    length: float
    p: float
    lengths: Optional[FloatArray]
    mus: Optional[FloatArray]
    ps: Optional[FloatArray]
    passive: Optional[IntArray]
    amplitude: Optional[float]
    phase_step: Optional[float]
    wave_direction: Optional[str]
    direction: Optional[str]
    amplitudes: Optional[FloatArray]
    phases: Optional[FloatArray]
    means: Optional[FloatArray]
    gait_csv: Optional[str]
    interpolation: Optional[str]
    period: float
    periods: int
    force: float
    mu: float
    rtol: float
    displacement: float
    displacement_per_period: float
    mean_velocity: float
    steps_per_period: int
    quadrature_displacement_per_period: float


class GaitResult(Result):
    """``peristalsis.gait``: the optimal gait at small deformations (§2.2, §3.2, eqs. 20–25):
    ε_n(t) = ρ_n sin(2πk t/T + ϑ_n), the top eigenvector of (iV, B).

    Lengths in the unit of ``length``, times in the unit of ``period``, phases in radians,
    strains dimensionless (scaled so that the cost per period is ``cost``).

    Attributes
    ----------
    segments : int; length, p, w, period, cost : float   the inputs
    lengths, mus, ps : float64 (segments,) or None (ps a list when it holds inf); passive :
                                int64 or None   a heterogeneous
                                body (then ``length`` is the mean length, ``p`` the largest
                                actuated exponent; moduli and phases are 0 on passive segments)
    a, b : str                  the cost matrices (``"zero"``, ``"identity"``, ``"dissipation"``)
    direction : str             ``"right"`` or ``"left"``, the motion asked for
    periodic : bool             the periodic (infinite) crawler
    solver : str                the eigensolver used
    eigenvalue : float          λ, the top eigenvalue of (iV, B)
    second_eigenvalue : float; relative_gap : float   the next one and (λ − λ₂)/λ
    residual : float            eigenvector residual
    harmonic : int              the harmonic k* of the optimum
    moduli : float64 (segments,)       ρ_n (None with ``summary=True``)
    phases : float64 (segments,)       ϑ_n in (−π, π] (None with ``summary=True``)
    phase_steps : float64 (segments − 1,)   ϑ_{n+1} − ϑ_n wrapped (None with ``summary=True``)
    ipd : Record                rho, step, theta0, max_relative_error and (without
                                ``summary``) relative_errors (segments,): the IPD fit (32)–(34)
    band : Record or None       with ``band=K``: eigenvalues (K,), displacements_per_period,
                                relative_gaps, residuals, next_eigenvalue, gap_after, and
                                (without ``summary``) moduli, phases (K, segments)
    wavenumber : int or None; wavenumber_formula : float or None   periodic crawler only
    displacement_per_period : float   the predicted 2πk*λc/T
    nonlinear_displacement_per_period : float or None   the same gait through eq. (11)
    nonlinear_note : str or None     why the nonlinear check was not evaluated
    tables : ``gait`` (segment, modulus, phase, ipd_modulus, ipd_phase, relative_error; N
             rows), ``field`` (t, segment, x_left, x_right, strain: the body over one period,
             (field_samples + 1)·N rows; not with ``summary``), ``band`` (rank, segment,
             eigenvalue, modulus, phase; with ``band``), ``strain_log`` (t, eps_1..eps_N)
    """

    _headline = ("segments", "p", "w", "eigenvalue", "harmonic", "displacement_per_period")
    segments: int
    length: float
    p: float
    lengths: Optional[FloatArray]
    mus: Optional[FloatArray]
    ps: Optional[FloatArray]
    passive: Optional[IntArray]
    w: float
    a: str
    b: str
    period: float
    cost: float
    direction: str
    eigenvalue: float
    second_eigenvalue: float
    relative_gap: float
    residual: float
    harmonic: int
    periodic: bool
    solver: str
    moduli: FloatArray
    phases: FloatArray
    phase_steps: FloatArray
    ipd: Record
    band: Optional[Record]
    wavenumber: Optional[int]
    wavenumber_formula: Optional[float]
    displacement_per_period: float
    nonlinear_displacement_per_period: Optional[float]
    nonlinear_note: Optional[str]


class FangResult(Result):
    """``peristalsis.fang``: harmonic gaits a sin(2πt/T + η_n) of Fang et al. (2015) with
    optimised phases against the eigen gait at the same cost (§4.1, Figure 11).

    Lengths in the unit of ``length``, times in the unit of ``period``, phases in radians,
    speeds in length/time.

    Attributes
    ----------
    segments, starts : int; length, p, amplitude, period : float   the inputs
    cost : float                the cost per period of the Fang gait (and of the eigen gait)
    fang_speed, eigen_speed : float   |mean velocity| of the best Fang gait, of the eigen gait
    gain : float                eigen_speed / fang_speed (signed)
    fang_linear_speed, eigen_linear_speed : float   the small-deformation predictions
    eigenvalue : float          λ of the eigen gait
    fang_direction, eigen_direction : str   ``"prograde"`` / ``"retrograde"``: the waves
                                relative to the motion
    motion : str                the direction of motion both are reported for (``"right"``)
    phase_differences : float64 (segments − 1,)   η_{n+1} − η_n of the best Fang gait
    symmetry_error : float      departure of those differences from their reflection
    starts_at_best : int        starts that reached the best speed
    relative_gradient : float   the optimiser's final relative gradient
    quadrature_check : float    relative difference of the speed by an independent quadrature
    eigen_moduli, eigen_phases, fang_phases : float64 (segments,)
    tables["phases"] : per segment, the Fang phase and the eigen gait's modulus and phase
    """

    _headline = ("segments", "p", "fang_speed", "eigen_speed", "gain")
    segments: int
    length: float
    p: float
    amplitude: float
    period: float
    starts: int
    cost: float
    fang_speed: float
    eigen_speed: float
    gain: float
    fang_linear_speed: float
    eigen_linear_speed: float
    eigenvalue: float
    fang_direction: str
    eigen_direction: str
    motion: str
    phase_differences: FloatArray
    symmetry_error: float
    starts_at_best: int
    relative_gradient: float
    quadrature_check: float
    eigen_moduli: FloatArray
    eigen_phases: FloatArray
    fang_phases: FloatArray


class OptimizeResult(Result):
    """``peristalsis.optimize``: the optimal gait at large deformations (problem 29) with K
    harmonics per segment, exact cost (28), admissibility margin, optional load.

    Lengths in the unit of ``length``, times in the unit of ``period``, forces in the unit of
    μ·length²/time.

    Attributes
    ----------
    segments, harmonics : int; length, p, w, period, force, mu, margin : float   the inputs
    lengths, mus, ps : float64 (segments,) or None (ps a list when it holds inf); passive :
                                int64 or None   a heterogeneous
                                body (then ``length`` is the mean length, ``p`` the largest
                                actuated exponent; passive segments have zero rows of coefficients and
                                moduli, phases 0; the cost is in units of ``mu``)
    target_cost : float; cost : float   the cost asked for and the cost reached (eq. 28)
    displacement, displacement_per_period : float   Δx0 per period of the optimum at ``force``
    mean_velocity : float       displacement / period
    eigen_gait_displacement : float   Δx0 of the eigen gait rescaled to the same cost
    gain : float                displacement / eigen_gait_displacement
    linear_prediction : float   λcT/2π, the small-deformation prediction (no load)
    multiplier : float          λ with ∇Δx0 ≈ λ∇D: marginal displacement per unit cost
    gradient_norm : float       relative projected gradient ‖Zᵀ∇Δx0‖·‖x‖/|Δx0|
    constraint_residual : float   |D − c|/c at the optimum
    iterations, continuation_stages : int   Newton steps and continuation stages
    starts, starts_agreeing : int   starts run and converged starts within 1e-9 of the best
    quadrature_nodes : int; quadrature_check : float   nodes M of the time quadrature and
                                the relative change of Δx0 and D from M to 2M nodes
    check_displacement : float; check_difference : float   the load line at ``force`` and its
                                relative difference from ``displacement``
    free_displacement : float; compliance : float   Δx0(F) = free_displacement + compliance·F
    stall_force, eigen_gait_stall_force : float or None   the forces at which Δx0 = 0
    min_stretch : float         min over segments and time of 1 + ε (≥ margin)
    active_margins : int64 (k,)   the segments (1-based) whose margin is active
    harmonic_content : float64 (harmonics,)   share of ∫ ε̇·ε̇ dt in each harmonic
    ipd_harmonic : int; ipd : Record   the dominant harmonic k and its IPD fit (as ``gait``)
    moduli, phases : float64 (segments,); phase_steps : float64 (segments − 1,)
                                of the dominant harmonic
    start_results : list of Record   per start: name, converged, and displacement and
                                iterations, or failure
    coefficients, eigen_gait_coefficients : Record   cos, sin : float64 (segments, harmonics),
                                a_nk and b_nk of ε_n = Σ_k a_nk cos(2πkt/T) + b_nk sin(2πkt/T)
    tables["coefficients"] : segment, harmonic, cos, sin, eigen_cos, eigen_sin
    """

    _headline = ("segments", "harmonics", "p", "cost", "displacement_per_period", "gain")
    segments: int
    length: float
    p: float
    lengths: Optional[FloatArray]
    mus: Optional[FloatArray]
    ps: Optional[FloatArray]
    passive: Optional[IntArray]
    w: float
    period: float
    harmonics: int
    force: float
    mu: float
    margin: float
    target_cost: float
    cost: float
    displacement: float
    displacement_per_period: float
    mean_velocity: float
    eigen_gait_displacement: float
    gain: float
    linear_prediction: float
    multiplier: float
    gradient_norm: float
    constraint_residual: float
    iterations: int
    continuation_stages: int
    starts: int
    starts_agreeing: int
    quadrature_nodes: int
    quadrature_check: float
    check_displacement: float
    check_difference: float
    free_displacement: float
    compliance: float
    stall_force: Optional[float]
    eigen_gait_stall_force: Optional[float]
    min_stretch: float
    active_margins: IntArray
    harmonic_content: FloatArray
    ipd_harmonic: int
    ipd: Record
    moduli: FloatArray
    phases: FloatArray
    phase_steps: FloatArray
    start_results: List[Record]
    coefficients: Record
    eigen_gait_coefficients: Record


class LoadCurveResult(Result):
    """``peristalsis.load_curve``: displacement per period against a constant external force
    and the stall force, for any gait (eq. 12 with a force: exactly affine in F).

    Lengths in the unit of ``length``, times in the unit of ``period``, forces in the unit of
    μ·length²/time.

    Attributes
    ----------
    segments, points : int; length, p, mu, period : float   the inputs (period: the gait's)
    lengths, mus, ps : float64 (segments,) or None (ps a list when it holds inf); passive :
                                int64 or None   a heterogeneous
                                body (then ``length`` is the mean length, ``p`` the largest
                                actuated exponent)
    amplitude, phase_step : float or None   the IPD gait ρ sin(2πt/T + nΔφ), if it was used
    gait_csv : str or None; interpolation : str or None   the strain log, if it was used
    coefficients_json : str or None; eigen_gait : bool or None   the coefficients file (as
                                given) and whether its eigen gait was used, if it was used
    free_displacement : float   Δx0 per period at F = 0 (= ∫ v·ε̇ dt)
    displacement_per_period : float   the same (the key every computation shares)
    compliance : float          dΔx0/dF (= ∫ q dt)
    stall_force : float         −free_displacement / compliance, where Δx0 = 0
    force_min, force_max : float   the range of the curve
    linearity_check : float     largest relative difference between the line and an
                                independent quadrature of eq. (12) at the ends of the range
    forces, displacements_per_period : float64 (points,)   the curve
    tables["load_curve"] : force, displacement_per_period
    """

    _headline = ("segments", "p", "free_displacement", "stall_force")
    segments: int
    length: float
    p: float
    lengths: Optional[FloatArray]
    mus: Optional[FloatArray]
    ps: Optional[FloatArray]
    passive: Optional[IntArray]
    mu: float
    amplitude: Optional[float]
    phase_step: Optional[float]
    gait_csv: Optional[str]
    interpolation: Optional[str]
    coefficients_json: Optional[str]
    eigen_gait: Optional[bool]
    period: float
    points: int
    free_displacement: float
    displacement_per_period: float
    compliance: float
    stall_force: float
    force_min: float
    force_max: float
    linearity_check: float
    forces: FloatArray
    displacements_per_period: FloatArray


CLASSES: Dict[str, type] = {
    "wave": WaveResult,
    "simulate": SimulateResult,
    "gait": GaitResult,
    "fang": FangResult,
    "optimize": OptimizeResult,
    "load-curve": LoadCurveResult,
}


def result(output: _native.Output) -> Result:
    """The result object of a native output (by its command)."""
    return CLASSES[output.command](output)
