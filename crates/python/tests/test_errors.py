"""Errors: `peristalsis.Error` (a ValueError) with the library's message, naming the argument as
the Python caller spelled it. Each message is compared with the command line's for the same
input, with the command line's spelling of options (`option --phase-step`, `--band`)
translated to Python's here, independently of the module's own translation."""

from __future__ import annotations

import math
import re

import pytest

import peristalsis
from conftest import CONFIGS

TAU = 2 * math.pi


def python_spelling(cli_message: str, names) -> str:
    """The command line's message as the Python layer should word it."""
    out = []
    for i, part in enumerate(cli_message.split("`")):
        if i % 2 == 0:  # outside back-quotes
            part = re.sub(
                r"(?<![\w-])option --([a-z][a-z0-9-]*)",
                lambda m: "argument `" + m.group(1).replace("-", "_") + "`",
                part,
            )
            part = re.sub(r"(?<![\w`-])--help\b", "help(peristalsis.FUNCTION)", part)
            part = re.sub(
                r"(?<![\w`-])--([a-z][a-z0-9-]*)",
                lambda m: "`" + m.group(1).replace("-", "_") + "`",
                part,
            )
        out.append(part)
    text = "`".join(out)
    for n in names:
        if "_" in n:
            text = re.sub(rf"(?<![\w-]){re.escape(n.replace('_', '-'))}(?![\w-])", n, text)
    return text


BAD = {
    "segments": ("gait", dict(segments=1, length=1.0, p=100, w=1.0), "segments"),
    "p_one": ("gait", dict(segments=5, length=1.0, p=1, w=1.0), "p"),
    "p_inf_gait": ("gait", dict(segments=5, length=1.0, p="inf", w=1.0), "p"),

    "band_periodic": ("gait", dict(segments=10, length=1.0, p=100, w=1.0, periodic=True, band=2), "band"),
    "field_samples": ("gait", dict(segments=10, length=1.0, p=100, w=1.0, field_samples=0), "field_samples"),
    "samples_per_period": (
        "simulate",
        dict(segments=5, length=1.0, p=100, amplitude=0.1, phase_step=1.0, period=1.0, periods=10, samples_per_period=10**9, tables=False),
        "samples_per_period",
    ),
    "dense_limit": ("gait", dict(segments=6000, length=1.0, p=100, w=1.0, solver="dense"), "segments"),
    "wave_samples": ("wave", dict(shape="smooth", amplitude=0.1, speed=1.0, length=1.0, p=2, t_end=1.0, samples=10**7), "samples"),
    "optimize_unknowns": ("optimize", dict(segments=600, length=1.0, p=100, w=1.0, cost=1.0, harmonics=2), "segments"),
    "fang_amplitude": ("fang", dict(segments=5, length=1.0, p=100, amplitude=1.5, period=1.0), "amplitude"),
    "load_curve_pinf": (
        "load_curve",
        dict(segments=6, length=1.0, p="inf", amplitude=0.2, phase_step=1.0471975511965976, period=1.0),
        "p",
    ),
    "load_curve_points": (
        "load_curve",
        dict(segments=5, length=1.0, p=100, amplitude=0.1, phase_step=1.0, period=1.0, points=1),
        "points",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_errors_are_the_libraries_in_python_spelling(cli, case):
    command, kwargs, name = BAD[case]
    with pytest.raises(peristalsis.Error) as e:
        getattr(peristalsis, command)(**kwargs)
    message = str(e.value)
    assert isinstance(e.value, ValueError)
    want = python_spelling(cli.error(command.replace("_", "-"), kwargs), kwargs).replace(
        "FUNCTION", command
    )
    assert message == want
    assert not re.search(r"(?<![\w`])--[a-z]", message.replace("`peristalsis", "")), message
    if name is not None:
        assert f"`{name}`" in message or f"{name} =" in message, message


# refused by clap on the command line (exit status 2), by serde or the library here
USAGE = {
    "p_negative": (
        "simulate",
        dict(segments=5, length=1.0, p=-1.0, amplitude=0.1, phase_step=1.0, period=1.0, periods=1),
        "argument `p`: p = -1 is not allowed: p must be in [0, ∞] (use inf for the limit)",
    ),
    "phase_step_missing": (
        "simulate",
        dict(segments=5, length=1.0, p=100, amplitude=0.1, period=1.0, periods=1),
        "argument `phase_step`: phase_step is required",
    ),
    "unknown_choice": (
        "gait",
        dict(segments=5, length=1.0, p=100, w=1.0, solver="fast"),
        "argument `solver`: unknown variant `fast`, expected one of `dense`, `structured`, `auto`",
    ),
    "negative_count": (
        "gait",
        dict(segments=-5, length=1.0, p=100, w=1.0),
        "argument `segments`: invalid value: integer `-5`, expected usize",
    ),
}


@pytest.mark.parametrize("case", sorted(USAGE))
def test_usage_errors(cli, case):
    command, kwargs, want = USAGE[case]
    assert cli.run([command, *__import__("conftest").flags(kwargs)], check=False).returncode == 2
    with pytest.raises(peristalsis.Error) as e:
        getattr(peristalsis, command)(**kwargs)
    assert str(e.value) == want


def test_type_errors_name_the_argument():
    with pytest.raises(peristalsis.Error, match="segments"):
        peristalsis.gait(segments="many", length=1.0, p=100, w=1.0)
    with pytest.raises(peristalsis.Error, match="p"):
        peristalsis.gait(segments=5, length=1.0, p="a lot", w=1.0)
    with pytest.raises(TypeError, match="argument `length`"):
        peristalsis.gait(segments=5, length=object(), p=100, w=1.0)
    with pytest.raises(TypeError):
        peristalsis.gait(segments=5, length=1.0, p=100)  # w is required, as on the command line
    with pytest.raises(TypeError):
        peristalsis.gait(segments=5, length=1.0, p=100, w=1.0, phase_step=1.0)  # not gait's
    with pytest.raises(peristalsis.Error, match="too large"):
        peristalsis.gait(segments=2**70, length=1.0, p=100, w=1.0)


def test_scenario_file_errors_name_file_line_and_key(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('command = "gait"\nsegments = 1\nlength = 1.0\np = 100\nw = 1.0\n')
    with pytest.raises(peristalsis.Error) as e:
        peristalsis.run(f)
    assert f"{f}:2:1: key `segments`" in str(e.value)
    f.write_text('command = "gait"\nsegmentz = 3\n')
    with pytest.raises(peristalsis.Error, match=r"bad.toml:2:1: unknown field `segmentz`"):
        peristalsis.run(f)
    with pytest.raises(peristalsis.Error, match="cannot read scenario"):
        peristalsis.run(tmp_path / "missing.toml")
    with pytest.raises(peristalsis.Error, match="sweep"):
        peristalsis.run(CONFIGS / "fig10_wavenumber_map.toml")
    with pytest.raises(peristalsis.Error, match="command"):
        peristalsis.run({"segments": 3})
    with pytest.raises(peristalsis.Error, match="unknown command"):
        peristalsis.run({"command": "walk"})


def test_building_block_errors_name_their_arguments():
    with pytest.raises(peristalsis.Error, match="argument `n`: n = 1"):
        peristalsis.v_matrix(1, 1.0, 100)
    with pytest.raises(peristalsis.Error, match="argument `p`"):
        peristalsis.v_matrix(5, 1.0, "inf")
    with pytest.raises(peristalsis.Error, match="argument `length`"):
        peristalsis.g_matrix(5, -1.0, 1.0)
    with pytest.raises(peristalsis.Error, match="inadmissible"):
        peristalsis.dissipation_matrix([0.1, -1.5], 1.0, 2.0)
    with pytest.raises(peristalsis.Error, match="argument `p`"):
        peristalsis.velocity_coefficients([0.1, 0.2], 1.0, -3)
