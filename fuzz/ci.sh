#!/usr/bin/env bash
# CI's short fuzz run (FUZZING.md): builds the cargo-fuzz targets, replays every committed
# finding (fuzz/regressions/TARGET/) once, then fuzzes each target for FUZZ_SECONDS (default 60)
# on a copy of its committed corpus. Exits non-zero on a crash, a timeout (an input slower than
# FUZZ_TIMEOUT seconds, default 10) or an out-of-memory (over 2048 MB).
#
#   fuzz/ci.sh                         # scenario, scenario_wide, sweep, strain_csv
#   FUZZ_TARGETS="sweep" FUZZ_SECONDS=10 fuzz/ci.sh
set -euo pipefail
cd "$(dirname "$0")"
seconds=${FUZZ_SECONDS:-60}
timeout=${FUZZ_TIMEOUT:-10}
targets=${FUZZ_TARGETS:-scenario scenario_wide sweep strain_csv}
export CARGO_TERM_COLOR=never
# only the stable toolchain may be installed: cargo fuzz passes -Z flags (sanitizer, coverage)
export RUSTC_BOOTSTRAP=1

if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install --locked cargo-fuzz
fi
# 16 codegen units instead of cargo-fuzz's 1: the instrumented release build of every
# dependency is CI's longest compile, and the targets run a few per cent slower at most
cargo fuzz build --codegen-units 16
bin=target/x86_64-unknown-linux-gnu/release

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for t in $targets; do
    dict=$t.dict
    [ -f "$dict" ] || dict=scenario.dict
    opts=(-timeout="$timeout" -rss_limit_mb=2048 -max_len=4096 -dict="$dict")
    if [ -d "regressions/$t" ] && [ -n "$(ls -A "regressions/$t")" ]; then
        echo "fuzz: $t: replaying regressions/$t"
        "$bin/$t" "${opts[@]}" -artifact_prefix="$work/" regressions/"$t"/*
    fi
    mkdir -p "$work/$t"
    cp corpus/"$t"/* "$work/$t"/
    echo "fuzz: $t: ${seconds}s on corpus/$t"
    status=0
    "$bin/$t" "${opts[@]}" -max_total_time="$seconds" -print_final_stats=1 \
        -artifact_prefix="$work/" "$work/$t" >"$work/$t.log" 2>&1 || status=$?
    grep -E '^#[0-9]+ +(INITED|DONE)|^stat::(number_of_executed_units|peak_rss_mb)' "$work/$t.log" || true
    if [ "$status" -ne 0 ]; then
        tail -n 60 "$work/$t.log"
        for f in "$work"/crash-* "$work"/timeout-* "$work"/oom-*; do
            [ -f "$f" ] && echo "fuzz: $t: finding $(basename "$f"), base64: $(base64 -w0 "$f")"
        done
        echo "fuzz: $t failed (libFuzzer exit $status)"
        exit 1
    fi
done
echo "fuzz: ok ($targets)"
