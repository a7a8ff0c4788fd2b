"""Shared helpers: the command-line binary of the same tree, and the CLI's spelling of arguments.

The reference for every number is the `peristalsis` command line built from this tree
($PERISTALSIS_BIN, else `target/release/peristalsis`); scripts/test-all points it at the
`target/debug/peristalsis` its `cargo test --workspace` built (opt-level 2, the same numbers). A
missing binary is a failure, not a skip: the comparisons are the point of the suite.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import pytest

ROOT = Path(__file__).resolve().parents[3]
CONFIGS = ROOT / "configs"


def binary() -> Path:
    path = Path(os.environ.get("PERISTALSIS_BIN", ROOT / "target" / "release" / "peristalsis"))
    if not path.exists():
        pytest.fail(
            f"{path} is missing: build it with `cargo build --release -p peristalsis-cli` "
            "(scripts/test-all does) or set PERISTALSIS_BIN"
        )
    return path


def flags(kwargs: Dict[str, Any]) -> List[str]:
    """Keyword arguments as the command line's flags."""
    out: List[str] = []
    for k, v in kwargs.items():
        if v is None:
            continue
        flag = "--" + k.replace("_", "-")
        if v is True:
            out.append(flag)
        elif v is False:
            continue
        elif isinstance(v, (list, tuple)):
            out += [flag, ",".join(repr(float(x)) if isinstance(x, float) else str(x) for x in v)]
        elif isinstance(v, float):
            out += [flag, "inf" if math.isinf(v) and v > 0 else repr(v)]
        else:
            out += [flag, str(v)]
    return out


class Cli:
    def __init__(self) -> None:
        self.path = binary()

    def run(self, args: Sequence[str], check: bool = True, cwd: Optional[Path] = None):
        p = subprocess.run(
            [str(self.path), "--quiet", *args],
            capture_output=True,
            text=True,
            cwd=cwd,
        )
        if check and p.returncode != 0:
            raise AssertionError(f"peristalsis {' '.join(args)} failed: {p.stderr}")
        return p

    def json_text(self, command: str, kwargs: Dict[str, Any]) -> str:
        return self.run([command, *flags(kwargs), "--format", "json"]).stdout

    def error(self, command: str, kwargs: Dict[str, Any]) -> str:
        p = self.run([command, *flags(kwargs), "--format", "json"], check=False)
        assert p.returncode == 1, (p.returncode, p.stdout, p.stderr)
        assert p.stderr.startswith("error: "), p.stderr
        return p.stderr[len("error: ") :].rstrip("\n")


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli()


def strict_equal(a: Any, b: Any, path: str = "") -> None:
    """Equal values of equal JSON types (1 and 1.0 differ; floats compared exactly)."""
    assert type(a) is type(b), f"{path}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{path}: keys {list(a)} vs {list(b)}"
        for k in a:
            strict_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: length {len(a)} vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            strict_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert a.hex() == b.hex(), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{path}: {a!r} vs {b!r}"


def load_json(text: str) -> Any:
    return json.loads(text)


def read_csv_exact(path):
    """pandas.read_csv with every number parsed exactly (Python's float(), round trip)."""
    import warnings

    import pandas as pd

    with warnings.catch_warnings():
        # pandas 3 deprecates the option (its default parser is to become exact); until then
        # the default is not guaranteed to round-trip the last bit
        warnings.simplefilter("ignore")
        return pd.read_csv(path, float_precision="round_trip")
