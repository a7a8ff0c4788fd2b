#!/usr/bin/env bash
# Runs criterion benches and their Python baselines on this machine and prints both timings and
# their ratios: `simulate` against SciPy (issue 2), the Figure 10 wavenumber map against
# NumPy (issue 4), the Figure 10 sweep end to end against NumPy (issue 17) and the optimal gait
# of a heterogeneous body against SciPy's eigh on the same matrices (issue 20).
# Usage: benches/compare.sh [simulate|fig10|sweep|body|all] (default all).
# Needs: python3 with numpy and scipy (pip install numpy scipy).
set -euo pipefail
cd "$(dirname "$0")/.."
which="${1:-all}"
case "$which" in simulate|fig10|sweep|body|all) ;; *) echo "usage: $0 [simulate|fig10|sweep|body|all]" >&2; exit 2;; esac

# median of a criterion result in seconds: criterion_median FILE NAME
criterion_median() {
    python3 - "$1" "$2" <<'PY'
import re, sys
txt = open(sys.argv[1]).read()
units = {'ns': 1e-9, 'µs': 1e-6, 'us': 1e-6, 'ms': 1e-3, 's': 1.0}
m = re.search(re.escape(sys.argv[2]) + r'\s*\n?\s*time:\s*\[\S+ \S+ (\S+) (\S+)', txt)
print(float(m.group(1)) * units[m.group(2)])
PY
}

if [[ "$which" == simulate || "$which" == all ]]; then
    cargo bench -p peristalsis-suite --bench simulate -- --noplot 2>/dev/null | tee /tmp/peristalsis-bench.txt | grep -E "^(simulate|integrate)|time:"
    python3 benches/scipy_simulate.py | tee /tmp/peristalsis-scipy.txt
    scipy=$(sed -n 's/.*scipy_seconds \([^ ]*\).*/\1/p' /tmp/peristalsis-scipy.txt)
    for name in simulate_n50_p100_50periods integrate_n50_p100_50periods_direct; do
        t=$(criterion_median /tmp/peristalsis-bench.txt "$name")
        python3 -c "import sys; t, s = map(float, sys.argv[2:]); print(f'{sys.argv[1]}: {t*1e3:.3f} ms; SciPy RK45 {s*1e3:.1f} ms; ratio {s/t:.0f}x')" "$name" "$t" "$scipy"
    done
fi

if [[ "$which" == fig10 || "$which" == all ]]; then
    # the Rust map is written before timing (FIG10_MAP) and compared point by point with NumPy's
    FIG10_MAP=/tmp/peristalsis-fig10-map.csv cargo bench -p peristalsis-suite --bench fig10 -- --noplot \
        2>/tmp/peristalsis-fig10-stderr.txt | tee /tmp/peristalsis-fig10-bench.txt | grep -E "^fig10|time:"
    grep '^fig10:' /tmp/peristalsis-fig10-stderr.txt
    python3 benches/numpy_fig10.py --out /tmp/numpy_fig10.csv | tee /tmp/peristalsis-numpy-fig10.txt
    python3 benches/numpy_fig10.py --compare /tmp/peristalsis-fig10-map.csv --out /tmp/numpy_fig10.csv
    args=()
    for name in fig10_closed_form/rayon fig10_closed_form/single_thread fig10_fft/rayon fig10_fft/single_thread; do
        args+=("$name" "$(criterion_median /tmp/peristalsis-fig10-bench.txt "$name")")
    done
    python3 - "${args[@]}" <<'PY'
import re, sys
txt = open('/tmp/peristalsis-numpy-fig10.txt').read()
numpy = {k: float(re.search(rf'numpy_{k}_seconds (\S+)', txt).group(1)) for k in ('dense', 'rows', 'batched')}
pairs = sys.argv[1:]
for name, t in zip(pairs[::2], map(float, pairs[1::2])):
    ratios = ', '.join(f'{k} {s/t:.0f}x' for k, s in numpy.items())
    goal = 'goals met' if t < 0.1 and numpy['dense'] / t >= 900 else 'goals NOT met'
    print(f'{name}: {t*1e3:.3f} ms; NumPy dense {numpy["dense"]:.1f} s, rows {numpy["rows"]:.2f} s, '
          f'batched {numpy["batched"]*1e3:.0f} ms; ratios {ratios} (< 0.1 s and >= 900x dense: {goal})')
PY
fi

if [[ "$which" == sweep || "$which" == all ]]; then
    # the sweep through the library (criterion), then the binary over the same file (heatmap
    # drawn too), then NumPy's dense per-point script; the output directories on disk ($SWEEP_OUT,
    # default target/) so that every file is synced as a user's would be
    out="${SWEEP_OUT:-$PWD/target/sweep-bench}"
    mkdir -p "$out"
    SWEEP_OUT="$out" cargo bench -p peristalsis-suite --bench sweep_fig10 -- --noplot \
        2>/tmp/peristalsis-sweep-stderr.txt | tee /tmp/peristalsis-sweep-bench.txt | grep -E "^fig10_sweep|time:"
    grep '^fig10_sweep:' /tmp/peristalsis-sweep-stderr.txt
    cargo build --release -p peristalsis-cli 2>/dev/null
    cli=$(python3 - "$out" <<'PY'
import os, shutil, statistics, subprocess, sys, time
out = os.path.join(sys.argv[1], 'cli')
times = []
for i in range(7):
    shutil.rmtree(out, ignore_errors=True)
    t = time.perf_counter()
    subprocess.run(['target/release/peristalsis', 'sweep', 'configs/fig10_wavenumber_map.toml',
                    '--out', out, '--quiet'], check=True, stdout=subprocess.DEVNULL)
    times.append(time.perf_counter() - t)
shutil.rmtree(out, ignore_errors=True)
print(statistics.median(times))
PY
)
    python3 benches/numpy_fig10.py --out /tmp/numpy_fig10.csv | tee /tmp/peristalsis-numpy-sweep.txt
    args=()
    for name in fig10_sweep/run_2_threads fig10_sweep/run_1_thread; do
        args+=("$name" "$(criterion_median /tmp/peristalsis-sweep-bench.txt "$name")")
    done
    args+=("cli_binary_sweep_median_of_7" "$cli")
    python3 - "${args[@]}" <<'PY'
import re, sys
txt = open('/tmp/peristalsis-numpy-sweep.txt').read()
dense = float(re.search(r'numpy_dense_seconds (\S+)', txt).group(1))
points = 248 * 200
pairs = sys.argv[1:]
for name, t in zip(pairs[::2], map(float, pairs[1::2])):
    ratio = dense / t
    print(f'{name}: {t*1e3:.1f} ms, {t/points*1e9:.0f} ns per point; NumPy dense {dense:.1f} s, '
          f'{dense/points*1e6:.0f} us per point; ratio {ratio:.0f}x (>= 900x: {"met" if ratio >= 900 else "NOT met"})')
PY
fi

if [[ "$which" == body || "$which" == all ]]; then
    # the bench writes the pencils it solves (BODY_GAIT_MATRICES), SciPy solves the same ones
    mats="${BODY_GAIT_MATRICES:-/tmp/peristalsis-body-gait}"
    mkdir -p "$mats"
    BODY_GAIT_MATRICES="$mats" cargo bench -p peristalsis-suite --bench body_gait -- --noplot \
        2>/tmp/peristalsis-body-stderr.txt | tee /tmp/peristalsis-body-bench.txt | grep -E "^body_gait|time:"
    grep '^body_gait:' /tmp/peristalsis-body-stderr.txt
    # SciPy twice: with OpenBLAS's default threads (what a script gets) and with one thread, as
    # the Rust side runs
    python3 benches/scipy_body_gait.py "$mats" | tee /tmp/peristalsis-scipy-body.txt
    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 python3 benches/scipy_body_gait.py "$mats" \
        | tee /tmp/peristalsis-scipy-body-1.txt
    echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
    for n in 100 1000; do
        t=$(criterion_median /tmp/peristalsis-body-bench.txt "body_gait/n$n")
        s=$(sed -n "s/^scipy_body_gait_n$n \([^ ]*\) .*/\1/p" /tmp/peristalsis-scipy-body.txt)
        s1=$(sed -n "s/^scipy_body_gait_n$n \([^ ]*\) .*/\1/p" /tmp/peristalsis-scipy-body-1.txt)
        python3 -c "import sys; t, s, s1 = map(float, sys.argv[2:]); print(f'body_gait/n{sys.argv[1]}: {t*1e3:.3f} ms; SciPy eigh {s*1e3:.2f} ms (default threads), {s1*1e3:.2f} ms (1 thread); ratios {s/t:.2f}x, {s1/t:.2f}x')" "$n" "$t" "$s" "$s1"
    done
fi
