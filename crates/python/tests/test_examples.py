"""The examples run: examples/python/fig6.py draws Figure 6 (a PNG of the expected size, with
the gait's numbers on stdout) and sweep_pandas.py prints its pivot table."""

from __future__ import annotations

import os
import subprocess
import sys

import pandas as pd

from conftest import read_csv_exact

import peristalsis
from conftest import ROOT

EXAMPLES = ROOT / "examples" / "python"


def run(script, *args, cwd):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, check=True, timeout=300)


def test_fig6_draws_the_figure(tmp_path):
    out = tmp_path / "fig6.png"
    p = run("fig6.py", str(out), cwd=tmp_path)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (1500, 560)
    g = peristalsis.run(ROOT / "configs" / "fig6_gait_n15.toml")
    assert f"eigenvalue {g.eigenvalue:.6g}" in p.stdout


def test_sweep_into_pandas(tmp_path):
    p = run("sweep_pandas.py", str(tmp_path / "s.csv"), cwd=tmp_path)
    df = read_csv_exact(tmp_path / "s.csv")
    assert len(df) == 28 * 5 and "wavenumber" in df.columns
    assert f"{len(df)} points" in p.stdout


def test_the_readme_example_runs():
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    scope: dict = {}
    exec(compile(code, "README.md (Python)", "exec"), scope)
    assert scope["g"].moduli.shape == (15,)
    assert scope["x0"].shape == (1001,) and scope["x0"].dtype.name == "float64"
    assert scope["w"].p == float("inf")
    assert len(scope["df"]) == 38 * 2 and "wavenumber" in scope["df"].columns
