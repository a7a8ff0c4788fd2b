"""Heterogeneous bodies (issue 20) from Python: ``lengths``, ``mus``, ``ps``, ``passive`` of
``gait``, ``simulate``, ``optimize`` and ``load_curve`` give the command line's JSON byte for
byte (lists or NumPy arrays),
equal-valued lists give the scalar arguments' result, and errors name the Python parameter."""

import json

import numpy as np
import pytest

import peristalsis

GAIT = dict(segments=5, w=1.0, lengths=[1.0, 2.0, 1.0, 1.5, 0.5], mus=[3.0, 1.0, 1.0, 1.0, 2.0],
            ps=[2.0, 3.0, 3.0, 4.0, 5.0], passive=[2])
SIM = dict(segments=3, lengths=[1.0, 2.0, 1.0], mus=[1.0, 3.0, 1.0], p=3.0, amplitude=0.1,
           phase_step=1.0, period=1.0, periods=1, passive=[2])


def test_gait_body_equals_the_cli(cli):
    r = peristalsis.gait(**GAIT)
    assert r.to_json() == cli.json_text("gait", GAIT)
    assert r.passive.dtype == np.int64 and r.passive.tolist() == [2]
    assert r.lengths.tolist() == GAIT["lengths"]
    assert r.moduli[1] == 0.0


def test_numpy_lists_are_accepted(cli):
    kw = {**GAIT, "lengths": np.array(GAIT["lengths"]), "mus": np.array(GAIT["mus"]),
          "passive": np.array([2])}
    assert peristalsis.gait(**kw) == peristalsis.gait(**GAIT)


def test_simulate_body_equals_the_cli(cli):
    r = peristalsis.simulate(**SIM, tables=False)
    assert r.to_json() == cli.json_text("simulate", SIM)


OPT = dict(segments=4, lengths=[1.5, 1.0, 1.0, 1.0], mus=[3.0, 1.0, 1.0, 1.0], p=3.0, w=0.5,
           cost=0.1, harmonics=1, passive=[1])
LC = dict(segments=3, lengths=[1.0, 2.0, 1.0], mus=[1.0, 3.0, 1.0], p=3.0, amplitude=0.1,
          phase_step=1.0, period=1.0, points=5, passive=[2])


def test_optimize_body_equals_the_cli(cli):
    r = peristalsis.optimize(**OPT)
    assert r.to_json() == cli.json_text("optimize", OPT)
    assert r.passive.tolist() == [1] and r.moduli[0] == 0.0
    assert r.coefficients.cos[0].tolist() == [0.0] and r.coefficients.sin[0].tolist() == [0.0]
    assert r.constraint_residual <= 1e-12 and r.gain >= 1.0 - 1e-9


def test_load_curve_body_equals_the_cli(cli):
    r = peristalsis.load_curve(**LC)
    assert r.to_json() == cli.json_text("load-curve", LC)
    assert r.amplitude == 0.1 and r.coefficients_json is None and r.eigen_gait is None
    # the line at F = 0 is simulate's quadrature of the same body and gait
    s = peristalsis.simulate(**{k: v for k, v in LC.items() if k != "points"}, periods=1,
                             tables=False)
    assert abs(r.free_displacement - s.quadrature_displacement_per_period) <= 1e-9 * abs(
        r.free_displacement)


def test_equal_lists_are_the_scalar_crawler():
    a = peristalsis.gait(segments=4, length=1.0, p=3.0, w=1.0)
    b = peristalsis.gait(segments=4, lengths=[1.0] * 4, ps=[3.0], w=1.0)
    assert a.to_json() == b.to_json()
    assert "lengths" not in json.loads(b.to_json())


@pytest.mark.parametrize(
    "kw, needles",
    [
        (dict(mus=[1.0, 2.0]), ["argument `mus`", "2 values"]),
        (dict(mus=[1.0, -1.0, 1.0]), ["argument `mus`", "segment 2"]),
        (dict(passive=[0]), ["argument `passive`", "segment 0"]),
        (dict(lengths=[1.0, 1.0, 1.0]), ["length", "lengths"]),
    ],
)
def test_errors_name_the_parameter(kw, needles):
    with pytest.raises(peristalsis.Error) as e:
        peristalsis.gait(**{**dict(segments=3, length=1.0, p=3.0, w=1.0), **kw})
    for n in needles:
        assert n in str(e.value), str(e.value)
    assert "--" not in str(e.value)
