"""The Python surface: the parameters are exactly the command's options (serde's list of
keys), their defaults are the library's (a call with only the required arguments equals the
call with every default spelled out), every function documents its units, results have a
short repr, dtypes and shapes are the documented ones, and the result classes annotate every
JSON field that the commands produce."""

from __future__ import annotations

import inspect
import math
import re

import numpy as np
import pytest

import peristalsis
from peristalsis import _native
from test_commands import CASES

COMMANDS = ["wave", "simulate", "gait", "fang", "optimize", "load_curve"]
REQUIRED = {
    "wave": dict(shape="smooth", speed=1.0, length=1.0, p=2, t_end=0.5),
    "simulate": dict(length=1.0, p=4, period=1.0, periods=1, segments=4, amplitude=0.1, phase_step=1.0),
    "gait": dict(segments=6, length=1.0, p=100, w=1.0),
    "fang": dict(segments=4, length=1.0, p=100, amplitude=0.05, period=1.0),
    "optimize": dict(segments=3, length=1.0, p=100, w=1.0, cost=0.2, harmonics=1),
    "load_curve": dict(length=1.0, p=100, segments=4, amplitude=0.1, phase_step=1.0, period=1.0),
}


def library_keys(command: str):
    """The scenario keys serde accepts, from its own message for an unknown key."""
    with pytest.raises(peristalsis.Error) as e:
        _native.compute(command.replace("_", "-"), {"no_such_key": 1})
    keys = re.findall(r"`([a-z0-9-]+)`", str(e.value).split("expected one of", 1)[1])
    return {k.replace("-", "_") for k in keys} - {"command", "format"}


@pytest.mark.parametrize("command", COMMANDS)
def test_parameters_are_the_commands_options(command):
    params = inspect.signature(getattr(peristalsis, command)).parameters
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params.values())
    assert set(params) - {"tables"} == library_keys(command)


@pytest.mark.parametrize("command", COMMANDS)
def test_defaults_are_the_librarys(command):
    params = inspect.signature(getattr(peristalsis, command)).parameters
    required = {k for k, p in params.items() if p.default is inspect.Parameter.empty}
    assert required <= set(REQUIRED[command])
    spelled = {k: p.default for k, p in params.items() if p.default is not inspect.Parameter.empty and k not in ("out", "tables")}
    spelled = {k: v for k, v in spelled.items() if v is not None}
    spelled.update(REQUIRED[command])
    name = command.replace("_", "-")
    bare = _native.compute(name, dict(REQUIRED[command]))
    full = _native.compute(name, spelled)
    assert bare.to_json() == full.to_json()
    assert bare == full


@pytest.mark.parametrize(
    "function",
    COMMANDS + ["run", "sweep", "v_matrix", "g_matrix", "dissipation_matrix", "velocity_coefficients"],
)
def test_docstrings_give_units(function):
    doc = inspect.getdoc(getattr(peristalsis, function))
    assert doc and len(doc) > 200 or function in ("run",), function
    if function not in ("run", "sweep"):
        assert re.search(r"unit|length³|radians", doc), function


def test_result_docstrings_list_their_fields():
    for cls in (peristalsis.WaveResult, peristalsis.SimulateResult, peristalsis.GaitResult,
                peristalsis.FangResult, peristalsis.OptimizeResult, peristalsis.LoadCurveResult):
        assert "Attributes" in cls.__doc__ and "unit" in cls.__doc__


def annotated(cls):
    out = set()
    for c in cls.__mro__:
        out |= set(getattr(c, "__annotations__", {}))
    return out - {"command", "_headline"}


@pytest.mark.parametrize("command", COMMANDS)
def test_annotations_cover_the_json_fields(command):
    cls = type(getattr(peristalsis, command)(**REQUIRED[command]))
    seen = set()
    for case, (c, kw) in CASES.items():
        if c == command:
            seen |= set(getattr(peristalsis, c)(**kw).to_dict()) - {"command"}
    assert seen, command
    assert seen <= annotated(cls), sorted(seen - annotated(cls))
    # an annotated field no case produces is None, not an AttributeError
    r = getattr(peristalsis, command)(**REQUIRED[command])
    for k in annotated(cls) - set(r.to_dict()):
        assert getattr(r, k) is None, (command, k)
    with pytest.raises(AttributeError, match="no field 'eigenvalu'"):
        r.eigenvalu


def test_repr_is_short():
    g = peristalsis.gait(segments=15, length=1.0, p=100, w=1.0)
    text = repr(g)
    assert text.startswith("GaitResult(segments=15, p=100") and "\n" not in text and len(text) < 200
    assert "moduli" not in text or "array" in text
    assert repr(g.ipd).startswith("Record(max_relative_error=")


def test_documented_dtypes_and_shapes():
    n = 15
    g = peristalsis.gait(segments=n, length=1.0, p=100, w=1.0, band=3, tables=True)
    for name, shape in [("moduli", (n,)), ("phases", (n,)), ("phase_steps", (n - 1,))]:
        a = getattr(g, name)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == shape, name
    assert g.ipd.relative_errors.shape == (n,)
    assert g.band.moduli.shape == (3, n) and g.band.moduli.dtype == np.float64
    assert g.band.eigenvalues.shape == (3,)
    assert isinstance(g.eigenvalue, float) and isinstance(g.harmonic, int) and isinstance(g.segments, int)
    t = g.tables["gait"]
    assert t["segment"].dtype == np.int64 and t["segment"].tolist() == list(range(1, n + 1))
    f = g.tables["field"]
    assert list(f) == ["t", "segment", "x_left", "x_right", "strain"]
    assert f["segment"].dtype == np.int64 and f["t"].shape == (51 * n,)
    s = peristalsis.simulate(**CASES["simulate_issue"][1])
    traj = s.tables["trajectory"]
    assert all(v.dtype == np.float64 and v.shape == (3 * 100 + 1,) for v in traj.values())
    lc = peristalsis.load_curve(**CASES["load_curve"][1])
    assert lc.forces.shape == (5,) and lc.displacements_per_period.shape == (5,)
    o = peristalsis.optimize(**CASES["optimize"][1])
    assert o.coefficients.cos.shape == (4, 2) and o.harmonic_content.shape == (2,)
    assert isinstance(o.start_results, list) and isinstance(o.start_results[0], peristalsis.Record)


def test_p_attribute_is_a_number():
    w = peristalsis.wave(**CASES["wave_square_pinf"][1])
    assert w.p == math.inf and w.to_dict()["p"] == "inf" and '"p": "inf"' in w.to_json()
    assert peristalsis.gait(segments=6, length=1.0, p=100, w=1.0).p == 100.0


def test_samples_per_period_is_another_name_for_field_samples():
    """`gait(samples_per_period=...)` is `--samples-per-period`, the alias of `--field-samples`."""
    kw = dict(segments=6, length=1.0, p=100, w=1.0, tables=True)
    a = peristalsis.gait(samples_per_period=7, **kw)
    b = peristalsis.gait(field_samples=7, **kw)
    c = peristalsis.gait(**kw)
    assert a.to_json() == b.to_json()
    # the field table has samples + 1 times (both ends of the period) of the 6 segments
    assert len(a.tables["field"]["t"]) == len(b.tables["field"]["t"]) == 8 * 6
    assert len(c.tables["field"]["t"]) == 51 * 6


def test_simulate_nodes_table_ends_at_the_trajectorys_xn():
    """`simulate(nodes=True)`: every node's position; x0 and xN are the trajectory's."""
    s = peristalsis.simulate(segments=4, length=0.25, p=4, amplitude=0.2, phase_step=1.0,
                             period=2.0, periods=2, samples_per_period=8, nodes=True)
    nodes, traj = s.tables["nodes"], s.tables["trajectory"]
    assert list(nodes) == ["t", "x0", "x1", "x2", "x3", "x4"]
    assert np.array_equal(nodes["x0"], traj["x0"]) and np.array_equal(nodes["x4"], traj["xN"])
    assert "nodes" not in peristalsis.simulate(segments=4, length=0.25, p=4, amplitude=0.2,
                                               phase_step=1.0, period=2.0, periods=2).tables
