"""Threads, signals and processes: calls from several threads at once give the serial results
and run with the GIL released; Ctrl-C (a SIGINT sent from another thread) raises
KeyboardInterrupt within a second, in a sweep (which stops between points and resumes to the
uninterrupted result) and in a single long command; a process forked after the rayon pool ran
(multiprocessing) still computes."""

from __future__ import annotations

import math
import multiprocessing
import signal
import threading
import time

import pandas as pd
import pytest

import peristalsis

TAU = 2 * math.pi


def gait_case(n: int):
    return dict(segments=n, length=1.0, p=100, w=1.0)


def slow_simulate():
    return dict(segments=60, length=1.0, p=100, amplitude=0.3, phase_step=TAU / 10, period=1.0, periods=2, rtol=1e-12)


def slow_wave():
    # about 1 s on the project's machine kind (each sample is a quadrature of eq. 5)
    return dict(shape="smooth", amplitude=0.6, speed=1.5, length=1.0, p=2, t_end=4.0, samples=800)


def test_threads_give_the_serial_results():
    cases = [("gait", gait_case(n)) for n in (5, 15, 30, 300)] + [("simulate", slow_simulate())]
    serial = [getattr(peristalsis, c)(**kw) for c, kw in cases]
    results = [None] * (3 * len(cases))
    errors = []

    def work(i):
        try:
            c, kw = cases[i % len(cases)]
            results[i] = getattr(peristalsis, c)(**kw)
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(results))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for i, r in enumerate(results):
        assert r == serial[i % len(cases)]


def test_long_calls_release_the_gil():
    """While a worker thread computes, the main thread keeps running Python code."""
    inside = threading.Event()
    done = threading.Event()

    def work():
        inside.set()
        peristalsis.wave(**slow_wave())
        done.set()

    t = threading.Thread(target=work)
    t.start()
    inside.wait()
    spins = 0
    start = time.perf_counter()
    while not done.is_set():
        spins += 1
    elapsed = time.perf_counter() - start
    t.join()
    # a held GIL would starve this loop for the whole call; free, it runs ~10⁶–10⁷ times/s
    assert elapsed > 0.05, "the call was too quick to tell"
    assert spins / elapsed > 1e5, (spins, elapsed)


def test_two_threads_overlap_in_the_library():
    """Two calls from two threads are inside the computation at the same time."""
    spans = []

    def work():
        a = time.perf_counter()
        peristalsis.wave(**slow_wave())
        spans.append((a, time.perf_counter()))

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = sorted(spans)
    assert b0 < a1, "the second call started only after the first ended"


def interrupt_after(seconds: float) -> dict:
    """Sends SIGINT to this process from another thread after `seconds`; records when."""
    sent = {}

    def fire():
        sent["at"] = time.perf_counter()
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

    timer = threading.Timer(seconds, fire)
    timer.start()
    sent["timer"] = timer
    return sent


# about 24 × 0.13 s of work: a few seconds on two threads
SLOW_SWEEP = {
    "command": "wave",
    "shape": "smooth",
    "amplitude": 0.6,
    "length": 1.0,
    "p": 2,
    "t-end": 1.0,
    "samples": 101,
    "grid": {"speed": {"linspace": [0.5, 2.0, 24]}},
    "sweep": {"checkpoint-every": 1000},
}


def test_ctrl_c_stops_a_sweep_within_a_second_and_it_resumes(tmp_path):
    sent = interrupt_after(0.5)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        peristalsis.sweep(SLOW_SWEEP, out=tmp_path / "s")
    raised = time.perf_counter()
    sent["timer"].join()
    assert "at" in sent, f"the sweep ended before the signal ({raised - start:.2f} s): make it longer"
    assert raised - sent["at"] < 1.0, raised - sent["at"]
    # the checkpoint holds what was done; resuming finishes to the uninterrupted result
    resumed = peristalsis.sweep(SLOW_SWEEP, out=tmp_path / "s", resume=True)
    whole = peristalsis.sweep(SLOW_SWEEP)
    pd.testing.assert_frame_equal(resumed, whole, check_exact=True)
    assert (tmp_path / "s" / "sweep.csv").exists()


def test_ctrl_c_stops_a_long_command_within_a_second():
    # a wave of 20,000 samples takes several seconds (each sample is a quadrature of eq. 5)
    kw = dict(shape="smooth", amplitude=0.6, speed=1.5, length=1.0, p=2, t_end=4.0, samples=20000)
    sent = interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        peristalsis.wave(**kw)
    raised = time.perf_counter()
    sent["timer"].join()
    assert raised - sent["at"] < 1.0, raised - sent["at"]
    # the module still works afterwards
    assert peristalsis.gait(**gait_case(5)).segments == 5


def _fang_in_child(q):
    r = peristalsis.fang(segments=5, length=1.0, p=100, amplitude=0.05, period=1.0, starts=4)
    q.put(r.to_json())


def test_a_forked_child_still_computes_in_parallel():
    parent = peristalsis.fang(segments=5, length=1.0, p=100, amplitude=0.05, period=1.0, starts=4)
    ctx = multiprocessing.get_context("fork")
    q = ctx.Queue()
    child = ctx.Process(target=_fang_in_child, args=(q,))
    child.start()
    child.join(timeout=60)
    if child.is_alive():
        child.kill()
        pytest.fail("the forked child hung in rayon's pool")
    assert child.exitcode == 0
    assert q.get(timeout=5) == parent.to_json()
