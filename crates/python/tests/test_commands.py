"""Every command against the command line's JSON for the same input, to the bit: the JSON text
byte for byte, `to_dict()` value for value (types included), every attribute against its JSON
field (arrays bit for bit, float64 or int64 as the JSON holds them), and the `--out` tables."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import peristalsis
from conftest import CONFIGS, flags, strict_equal

TAU = 2 * math.pi

CASES: Dict[str, tuple] = {
    # the calls of the issue
    "gait_issue": ("gait", dict(segments=15, length=1.0, p=100, w=1.0)),
    "simulate_issue": (
        "simulate",
        dict(segments=12, length=1.0, p=4, amplitude=0.2, phase_step=TAU / 12, period=2.0, periods=3),
    ),
    # gait: the solvers, the periodic crawler, a band, summary, left, other costs
    "gait_structured": ("gait", dict(segments=40, length=0.5, p=20, w=0.1)),
    "gait_dense_band": ("gait", dict(segments=12, length=1.0, p=100, w=1.0, band=3, solver="dense")),
    "gait_periodic": ("gait", dict(segments=30, length=1.0, p=100, w=0.01, periodic=True)),
    "gait_summary": ("gait", dict(segments=2000, length=1.0, p=100, w=1.0, summary=True, band=2)),
    "gait_left_identity": (
        "gait",
        dict(segments=9, length=2.0, p=0.5, w=0.0, b="identity", direction="left", period=3.0, cost=2.0),
    ),
    "gait_a_identity": ("gait", dict(segments=8, length=1.0, p=10, w=1.0, a="identity", b="zero")),
    # simulate: p = inf (float and text), per-segment harmonics, a strain log, a force
    "simulate_pinf": (
        "simulate",
        dict(segments=10, length=1.0, p=math.inf, amplitude=0.3, phase_step=TAU / 10, period=1.0, periods=2),
    ),
    "simulate_pinf_text": (
        "simulate",
        dict(segments=10, length=1.0, p="inf", amplitude=0.3, phase_step=TAU / 10, period=1.0, periods=2),
    ),
    "simulate_harmonics": (
        "simulate",
        dict(
            amplitudes=[0.073, 0.076, 0.077, 0.076, 0.073],
            phases=[0.0, 1.078, 2.147, -3.067, -1.989],
            means=[0.0, 0.01, 0.0, -0.01, 0.0],
            length=1.0,
            p=100,
            period=1.0,
            periods=4,
            samples_per_period=20,
        ),
    ),
    "simulate_log_force": (
        "simulate",
        dict(
            gait_csv=str(CONFIGS / "data" / "robot_log.csv"),
            length=0.05,
            p=20,
            period=2.0,
            periods=3,
            force=-0.001,
            interpolation="linear",
        ),
    ),
    # wave: the three shapes, p = inf both ways
    "wave_smooth": ("wave", dict(shape="smooth", amplitude=0.6, speed=1.5, length=1.0, p=2, t_end=1.0, samples=41)),
    "wave_square_pinf": (
        "wave",
        dict(shape="square", amplitude=0.6, xi=0.5, speed=1.5, length=1.0, p=math.inf, t_end=1.0, samples=41),
    ),
    "wave_square_pinf_text": (
        "wave",
        dict(shape="square", amplitude=0.6, xi=0.5, speed=1.5, length=1.0, p="inf", t_end=1.0, samples=41),
    ),
    "wave_fourier": (
        "wave",
        dict(shape="fourier", mean=0.0, cos=[0.3, -0.1], sin=[0.0, 0.05], speed=1.0, length=1.0, p=10, t_end=0.5, samples=21),
    ),
    "fang": ("fang", dict(segments=6, length=1.0, p=100, amplitude=0.05, period=1.0, starts=3, seed=7)),
    "optimize": ("optimize", dict(segments=4, length=1.0, p=100, w=1.0, cost=0.5, harmonics=2)),
    "optimize_load": (
        "optimize",
        dict(segments=3, length=1.0, p=20, w=0.5, cost=0.2, harmonics=1, force=-0.001, margin=0.2),
    ),
    "load_curve": (
        "load_curve",
        dict(segments=10, length=1.0, p=100, amplitude=0.3, phase_step=TAU / 10, period=1.0, points=5),
    ),
}


def call(command: str, kwargs: Dict[str, Any], **extra: Any) -> peristalsis.Result:
    return getattr(peristalsis, command)(**kwargs, **extra)


def cli_name(command: str) -> str:
    return command.replace("_", "-")


def check_attributes(r: Any, d: Dict[str, Any], path: str = "") -> None:
    """Every attribute against its JSON field."""
    for k, v in d.items():
        a = getattr(r, k)
        where = f"{path}.{k}"
        if isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            want = np.int64 if all(isinstance(x, int) for x in v) else np.float64
            assert isinstance(a, np.ndarray), where
            assert a.dtype == want and a.shape == (len(v),), (where, a.dtype, a.shape)
            ref = np.array(v, dtype=want)
            assert np.array_equal(a.view(np.int64), ref.view(np.int64)), where
        elif isinstance(v, list) and v and all(isinstance(x, list) for x in v) and all(
            len(x) == len(v[0]) and all(isinstance(y, (int, float)) for y in x) for x in v
        ):
            assert isinstance(a, np.ndarray) and a.ndim == 2, where
            assert a.shape == (len(v), len(v[0])), where
            ref = np.array(v, dtype=a.dtype)
            assert np.array_equal(a.view(np.int64), ref.view(np.int64)), where
        elif isinstance(v, list) and not v:
            want = np.int64 if k == "active_margins" else np.float64
            assert isinstance(a, np.ndarray) and a.dtype == want and a.shape == (0,), where
        elif isinstance(v, dict):
            assert isinstance(a, peristalsis.Record), where
            check_attributes(a, v, where)
        elif isinstance(v, list):
            assert isinstance(a, list) and len(a) == len(v), where
            for i, (x, y) in enumerate(zip(a, v)):
                if isinstance(y, dict):
                    check_attributes(x, y, f"{where}[{i}]")
                else:
                    assert x == y, where
        elif v == "inf":
            assert a == math.inf and isinstance(a, float), where
        elif isinstance(v, float):
            assert isinstance(a, float) and a.hex() == v.hex(), (where, a, v)
        else:
            assert type(a) is type(v) and a == v, (where, a, v)


@pytest.mark.parametrize("case", sorted(CASES))
def test_json_and_attributes_equal_the_cli(cli, case):
    command, kwargs = CASES[case]
    r = call(command, kwargs)
    text = cli.json_text(cli_name(command), kwargs)
    assert r.to_json() == text
    d = json.loads(text)
    strict_equal(r.to_dict(), d)
    check_attributes(r, d)
    assert r.command == d["command"]
    assert type(r).__name__ == {
        "wave": "WaveResult",
        "simulate": "SimulateResult",
        "gait": "GaitResult",
        "fang": "FangResult",
        "optimize": "OptimizeResult",
        "load_curve": "LoadCurveResult",
    }[command]


@pytest.mark.parametrize(
    "case", ["gait_issue", "gait_dense_band", "simulate_pinf", "wave_fourier", "fang", "optimize", "load_curve"]
)
def test_out_files_equal_the_cli(cli, case, tmp_path):
    command, kwargs = CASES[case]
    cli.run([cli_name(command), *flags(kwargs), "--out", str(tmp_path / "cli")])
    r = call(command, kwargs, out=tmp_path / "py")
    cli_files = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == cli_files
    for name in cli_files:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # the tables as columns: each column the CSV's, bit for bit
    csvs = [n for n in cli_files if n.endswith(".csv")]
    assert sorted(r.tables) == sorted(n[: -len(".csv")] for n in csvs)
    for name in csvs:
        stem = name[: -len(".csv")]
        text = (tmp_path / "cli" / name).read_text()
        assert r.table_csv(stem) == text
        lines = text.splitlines()
        header = lines[0].split(",")
        assert list(r.tables[stem]) == header
        rows = [line.split(",") for line in lines[1:]]
        for j, col in enumerate(header):
            got = r.tables[stem][col]
            assert got.shape == (len(rows),)
            if col in ("segment", "harmonic", "rank"):
                assert got.dtype == np.int64
                assert got.tolist() == [int(row[j]) for row in rows]
            else:
                assert got.dtype == np.float64
                want = np.array([float(row[j]) for row in rows])
                assert np.array_equal(got.view(np.int64), want.view(np.int64)), (name, col)


def test_p_inf_spellings_agree():
    _, kw = CASES["wave_square_pinf"]
    a = peristalsis.wave(**kw)
    b = peristalsis.wave(**{**kw, "p": "inf"})
    c = peristalsis.wave(**{**kw, "p": float("inf")})
    assert a == b == c
    assert a.p == math.inf and a.to_dict()["p"] == "inf"
    _, kw = CASES["simulate_pinf"]
    assert peristalsis.simulate(**kw) == peristalsis.simulate(**{**kw, "p": "inf"})


def test_numpy_inputs_are_accepted(cli):
    g = peristalsis.gait(segments=np.int64(12), length=np.float32(1.0), p=np.float64(100.0), w=1)
    assert g == peristalsis.gait(segments=12, length=1.0, p=100.0, w=1.0)
    s = peristalsis.simulate(
        amplitudes=g.moduli, phases=g.phases, length=1.0, p=100, period=1.0 / g.harmonic, periods=2
    )
    text = cli.json_text(
        "simulate",
        dict(amplitudes=g.moduli.tolist(), phases=g.phases.tolist(), length=1.0, p=100, period=1.0 / g.harmonic, periods=2),
    )
    assert s.to_json() == text


def test_gait_chains_into_simulate_and_load_curve(cli, tmp_path):
    """gait(out=...) writes the forms the other commands read, as the command line does."""
    peristalsis.gait(segments=8, length=1.0, p=100, w=1.0, out=tmp_path)
    s = peristalsis.run(tmp_path / "harmonics.toml")
    assert s.to_json() == cli.run(["run", str(tmp_path / "harmonics.toml"), "--format", "json"]).stdout
    kw = dict(coefficients_json=str(tmp_path / "coefficients.json"), length=1.0, p=100, points=3)
    assert peristalsis.load_curve(**kw).to_json() == cli.json_text("load-curve", kw)


@pytest.mark.parametrize(
    "config", ["fig6_gait_n15.toml", "peristalsis_n50.toml", "load_curve.toml", "fig4/smooth_pinf.toml"]
)
def test_run_a_scenario_file(cli, config, tmp_path):
    path = CONFIGS / config
    r = peristalsis.run(path, out=tmp_path / "py")
    text = cli.run(["run", str(path), "--format", "json", "--out", str(tmp_path / "cli")]).stdout
    assert r.to_json() == text
    for f in (tmp_path / "cli").iterdir():
        assert (tmp_path / "py" / f.name).read_bytes() == f.read_bytes()


def test_run_a_dict_equals_the_keywords():
    d = {"command": "simulate", "segments": 12, "length": 1.0, "p": 4, "amplitude": 0.2,
         "phase-step": TAU / 12, "period": 2.0, "periods": 3}
    via_dict = peristalsis.run(d)
    snake = {k.replace("-", "_"): v for k, v in d.items() if k != "command"}
    assert via_dict == peristalsis.simulate(**snake)
    assert peristalsis.run({**snake, "command": "simulate"}) == via_dict
    assert isinstance(peristalsis.run({"command": "load-curve", **CASES["load_curve"][1]}), peristalsis.LoadCurveResult)


def test_tables_can_be_skipped():
    _, kw = CASES["simulate_issue"]
    full = peristalsis.simulate(**kw)
    bare = peristalsis.simulate(**kw, tables=False)
    assert bare.tables == {} and full.tables["trajectory"]["t"].shape == (3 * 100 + 1,)
    assert bare.to_json() == full.to_json()
    g = peristalsis.gait(segments=15, length=1.0, p=100, w=1.0, summary=True)
    assert g.tables == {} and g.moduli is None
    # the tables that repeat the JSON's arrays are computed on request
    assert peristalsis.gait(segments=15, length=1.0, p=100, w=1.0).tables == {}
    assert sorted(peristalsis.gait(segments=15, length=1.0, p=100, w=1.0, tables=True).tables) == [
        "field", "gait", "strain_log"
    ]
    assert sorted(peristalsis.gait(segments=15, length=1.0, p=100, w=1.0, summary=True, tables=True).tables) == [
        "gait", "strain_log"
    ]
