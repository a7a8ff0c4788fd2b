"""The type stubs: mypy's stubtest checks peristalsis/_native.pyi against the compiled module,
and mypy type-checks the examples and a typed use of the public API."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import peristalsis
from conftest import ROOT

USE = '''
import numpy as np
import numpy.typing as npt
import peristalsis

g: peristalsis.GaitResult = peristalsis.gait(segments=15, length=1.0, p=100, w=1.0)
m: npt.NDArray[np.float64] | None = g.moduli
lam: float = g.eigenvalue
s = peristalsis.simulate(length=1.0, p="inf", period=1.0, periods=2, segments=4, amplitude=0.1, phase_step=1.0)
d: float = s.displacement
v: npt.NDArray[np.float64] = peristalsis.v_matrix(5, 1.0, 100)
'''


def mypy(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True)


def test_stubtest_native_module():
    p = mypy("mypy.stubtest", "peristalsis._native", "--ignore-missing-stub")
    assert p.returncode == 0, p.stdout + p.stderr


def test_py_typed_is_installed():
    assert (Path(peristalsis.__file__).parent / "py.typed").exists()
    assert (Path(peristalsis.__file__).parent / "_native.pyi").exists()


def test_mypy_accepts_typed_use_and_examples(tmp_path):
    f = tmp_path / "use.py"
    f.write_text(USE)
    p = mypy("mypy", "--python-version", "3.11", str(f), str(ROOT / "examples" / "python"))
    assert p.returncode == 0, p.stdout + p.stderr
