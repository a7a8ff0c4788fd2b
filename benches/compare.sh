#!/usr/bin/env bash
# Runs the simulate benchmark (criterion) and the SciPy baseline on this machine and prints
# both timings and their ratios. Needs: python3 with numpy and scipy (pip install numpy scipy).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo bench -p peristalsis-suite --bench simulate -- --noplot 2>/dev/null | tee /tmp/peristalsis-bench.txt | grep -E "^(simulate|integrate)|time:"
python3 benches/scipy_simulate.py | tee /tmp/peristalsis-scipy.txt
python3 - <<'PY'
import re
txt = open('/tmp/peristalsis-bench.txt').read()
units = {'ns': 1e-9, 'µs': 1e-6, 'us': 1e-6, 'ms': 1e-3, 's': 1.0}
def median(name):
    m = re.search(name + r'\s*\n?\s*time:\s*\[\S+ \S+ (\S+) (\S+)', txt)
    return float(m.group(1)) * units[m.group(2)]
scipy = float(re.search(r'scipy_seconds (\S+)', open('/tmp/peristalsis-scipy.txt').read()).group(1))
for name in ['simulate_n50_p100_50periods', 'integrate_n50_p100_50periods_direct']:
    t = median(name)
    print(f'{name}: {t*1e3:.3f} ms; SciPy RK45 {scipy*1e3:.1f} ms; ratio {scipy/t:.0f}x')
PY
