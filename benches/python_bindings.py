"""The cost of calling the library from Python (issue 18), in one run:

1. ``peristalsis.gait(segments=15, ...)``: a Python call against the same computation timed
   in Rust in the same process (``_native.time_library``: the scenario parsed once, then only
   ``Scenario::compute``); the overhead is the difference of the medians.
2. ``gait(segments=10**6, summary=True)``: the same, as a ratio.
3. A sweep (``configs/fig10_wavenumber_map.toml``, 49,600 points) from Python against
   ``peristalsis sweep`` (the release binary), alternated, median of the runs.

    python benches/python_bindings.py [--quick]

Prints a Markdown table (benches/README.md records it). Needs the package installed
(``pip install ./crates/python``) and ``target/release/peristalsis``.
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import peristalsis
from peristalsis import _native

ROOT = Path(__file__).resolve().parents[1]
QUICK = "--quick" in sys.argv


def per_call_python(kw, calls):
    times = []
    for _ in range(calls):
        start = time.perf_counter()
        peristalsis.gait(**kw)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def per_call_rust(kw, calls):
    return statistics.median(_native.time_library("gait", kw, calls))


def overhead(kw, rounds, calls):
    """Interleaved rounds of `calls` calls each; per-call medians on both sides (a mean would
    add the preemptions of a shared machine), then the median over the rounds."""
    py, rs = [], []
    peristalsis.gait(**kw)  # warm up
    for _ in range(rounds):
        py.append(per_call_python(kw, calls))
        rs.append(per_call_rust(kw, calls))
    return statistics.median(py), statistics.median(rs)


def sweep_times(rounds):
    cfg = ROOT / "configs" / "fig10_wavenumber_map.toml"
    cli = ROOT / "target" / "release" / "peristalsis"
    py, rs = [], []
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as d:
            start = time.perf_counter()
            subprocess.run([str(cli), "--quiet", "sweep", str(cfg), "--out", f"{d}/cli"], check=True,
                           capture_output=True)
            rs.append(time.perf_counter() - start)
            start = time.perf_counter()
            df = peristalsis.sweep(cfg, out=f"{d}/py")
            py.append(time.perf_counter() - start)
            assert (Path(d) / "py" / "sweep.csv").read_bytes() == (Path(d) / "cli" / "sweep.csv").read_bytes()
            assert len(df) == 49_600
    return statistics.median(py), statistics.median(rs)


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main():
    print(f"load average before: {load()}")
    rows = []
    for n in (15, 2):
        kw = dict(segments=n, length=1.0, p=100, w=1.0)
        py, rs = overhead(kw, rounds=5 if QUICK else 21, calls=50 if QUICK else 400)
        rows.append((f"`gait(segments={n})`", f"{rs * 1e6:.1f} µs", f"{py * 1e6:.1f} µs",
                     f"**{(py - rs) * 1e6:+.1f} µs** ({py / rs:.3f}×)",
                     "< 20 µs" if n == 15 else "(the constant part)"))
    large = dict(segments=10**6, length=1.0, p=100, w=1.0, summary=True)
    py, rs = overhead(large, rounds=3 if QUICK else 31, calls=1)
    rows.append(("`gait(segments=10**6, summary=True)`", f"{rs * 1e3:.1f} ms", f"{py * 1e3:.1f} ms",
                 f"**{(py / rs - 1) * 100:+.2f} %**", "< 5 %"))
    py, rs = sweep_times(rounds=1 if QUICK else 5)
    rows.append(("fig10 sweep (49,600 points, 2 threads)", f"{rs:.2f} s (CLI)", f"{py:.2f} s",
                 f"**{py / rs:.3f}×**", "as fast as the CLI"))
    print("| workload | Rust | Python | overhead | goal |")
    print("|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
