"""Results pickle exactly (the JSON text and the tables survive, attributes are rebuilt), in
this process and in another one."""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pytest

import peristalsis
from test_commands import CASES, call


@pytest.mark.parametrize("case", ["gait_issue", "gait_dense_band", "simulate_pinf", "wave_smooth", "fang", "optimize", "load_curve"])
def test_pickle_round_trip(case):
    command, kwargs = CASES[case]
    r = call(command, kwargs)
    for protocol in (2, pickle.HIGHEST_PROTOCOL):
        back = pickle.loads(pickle.dumps(r, protocol=protocol))
        assert type(back) is type(r)
        assert back == r
        assert back.to_json() == r.to_json()
        assert back.to_dict() == r.to_dict()
        for k in r.to_dict():
            a, b = getattr(r, k), getattr(back, k)
            if isinstance(a, np.ndarray):
                assert a.dtype == b.dtype and np.array_equal(a.view(np.int64), b.view(np.int64))
            else:
                assert a == b
        assert sorted(back.tables) == sorted(r.tables)
        for name in r.tables:
            assert back.table_csv(name) == r.table_csv(name)


def test_unpickled_in_another_process():
    r = peristalsis.gait(segments=15, length=1.0, p=100, w=1.0)
    code = "import pickle, sys; r = pickle.load(sys.stdin.buffer); sys.stdout.write(r.to_json())"
    out = subprocess.run([sys.executable, "-c", code], input=pickle.dumps(r), capture_output=True, check=True)
    assert out.stdout.decode() == r.to_json()


def test_results_are_not_equal_across_inputs():
    a = peristalsis.gait(segments=15, length=1.0, p=100, w=1.0)
    b = peristalsis.gait(segments=15, length=1.0, p=100, w=2.0)
    assert a != b and a != a.to_dict()
