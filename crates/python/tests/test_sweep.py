"""Sweeps: the DataFrame against the command line's sweep.csv (read back by pandas with exact
float parsing; columns, dtypes and every value), the CSV bytes of both, a dict against the same
file, thread counts, failed points, and the dict of arrays without pandas."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from conftest import read_csv_exact
import pytest

import peristalsis
from conftest import CONFIGS

SWEEP = """\
command = "gait"
length = 1.0
p = 100
period = 1.0

[grid]
segments = { range = [3, 40] }
w = [0.0, { logspace = [1e-2, 10.0, 5] }]

[sweep]
checkpoint-every = 64
"""

FAILING = """\
command = "simulate"
length = 1.0
p = 100
period = 1.0
periods = 2
amplitude = 0.2
phase-step = 0.7

[grid]
segments = [3, 4]
rtol = [1e-8, -1.0]
"""


def cli_frame(cli, path: Path, out: Path, *extra: str) -> pd.DataFrame:
    p = cli.run(["sweep", str(path), "--out", str(out), *extra], check=False)
    assert p.returncode in (0, 3), p.stderr
    return read_csv_exact(out / "sweep.csv")


@pytest.fixture
def sweep_file(tmp_path) -> Path:
    f = tmp_path / "grid.toml"
    f.write_text(SWEEP)
    return f


def test_dataframe_equals_the_cli_csv(cli, sweep_file, tmp_path):
    ref = cli_frame(cli, sweep_file, tmp_path / "cli")
    df = peristalsis.sweep(sweep_file)
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == list(ref.columns)
    assert dict(df.dtypes) == dict(ref.dtypes)
    pd.testing.assert_frame_equal(df, ref, check_exact=True)
    assert len(df) == 38 * 6 and df["segments"].dtype == np.int64
    # integer, float, bool and text columns, as pandas reads them
    assert df["harmonic"].dtype == np.int64 and df["eigenvalue"].dtype == np.float64
    assert df["periodic"].dtype == np.bool_ and not df["periodic"].any()
    assert df["solver"].dtype == ref["solver"].dtype and set(df["solver"]) == {"dense", "structured"}
    # with out=, the same files as the command line's
    peristalsis.sweep(sweep_file, out=tmp_path / "py")
    for name in ("sweep.csv", "sweep.toml"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()


def test_fig10_sweep_equals_the_cli(cli, tmp_path):
    """The paper's Figure 10 grid (49,600 points) byte for byte."""
    path = CONFIGS / "fig10_wavenumber_map.toml"
    cli.run(["sweep", str(path), "--out", str(tmp_path / "cli")])
    df = peristalsis.sweep(path, out=tmp_path / "py")
    csv = (tmp_path / "cli" / "sweep.csv").read_bytes()
    assert (tmp_path / "py" / "sweep.csv").read_bytes() == csv
    ref = read_csv_exact(tmp_path / "cli" / "sweep.csv")
    pd.testing.assert_frame_equal(df, ref, check_exact=True)


def test_dict_and_threads_give_the_same_frame(sweep_file):
    import tomllib

    d = tomllib.loads(SWEEP)
    one = peristalsis.sweep(sweep_file, threads=1)
    pd.testing.assert_frame_equal(peristalsis.sweep(d, threads=2), one, check_exact=True)
    pd.testing.assert_frame_equal(peristalsis.sweep(sweep_file, threads=3), one, check_exact=True)


def test_failed_points_warn_and_fill_the_error_column(cli, tmp_path):
    f = tmp_path / "failing.toml"
    f.write_text(FAILING)
    ref = cli_frame(cli, f, tmp_path / "cli")
    with pytest.warns(peristalsis.PeristalsisWarning, match="2 of 4 points failed"):
        df = peristalsis.sweep(f)
    pd.testing.assert_frame_equal(df, ref, check_exact=True)
    assert df["error"].isna().sum() == 2 and df["displacement"].isna().sum() == 2


def test_progress_callback_and_resume(sweep_file, tmp_path):
    seen = []
    df = peristalsis.sweep(sweep_file, progress=lambda done, total: seen.append((done, total)), out=tmp_path / "o")
    assert seen[-1] == (len(df), len(df))
    assert all(a <= b for (a, _), (b, _) in zip(seen, seen[1:]))
    # a finished directory: resuming computes nothing and gives the same frame
    again = peristalsis.sweep(sweep_file, out=tmp_path / "o", resume=True)
    pd.testing.assert_frame_equal(again, df, check_exact=True)
    with pytest.raises(peristalsis.Error, match="already holds a sweep"):
        peristalsis.sweep(sweep_file, out=tmp_path / "o")
    with pytest.raises(peristalsis.Error, match="argument `threads`"):
        peristalsis.sweep(sweep_file, threads=0)


def test_shards_cover_the_grid(sweep_file, tmp_path):
    whole = peristalsis.sweep(sweep_file)
    parts = [peristalsis.sweep(sweep_file, shard=f"{k}/3", out=tmp_path / f"s{k}") for k in range(3)]
    assert sum(len(p) for p in parts) == len(whole)
    with pytest.raises(peristalsis.Error, match="argument `shard`"):
        peristalsis.sweep(sweep_file, shard="3/3")


def test_without_pandas_a_dict_of_arrays(sweep_file):
    code = textwrap.dedent(
        f"""
        import sys, json
        sys.modules["pandas"] = None  # import pandas raises ImportError
        import numpy as np, peristalsis
        d = peristalsis.sweep({str(sweep_file)!r})
        print(json.dumps({{k: [str(v.dtype), v.shape[0], v[:3].tolist()] for k, v in d.items()}}))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    got = json.loads(out)
    df = peristalsis.sweep(sweep_file)
    assert list(got) == list(df.columns)
    for name, (dtype, n, head) in got.items():
        assert n == len(df)
        if df[name].dtype.kind in "ifb":
            assert dtype == str(df[name].dtype)
            assert head == df[name].iloc[:3].tolist()
        else:
            assert dtype == "object"
