#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, builds, runs the whole test suite (ctest) and the
# metric regression gate, then
# the tests again under AddressSanitizer + UndefinedBehaviorSanitizer and a short fuzz smoke run of
# every parser (docs/reliability.md). Any sanitizer report or fuzz finding fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${TASC_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"

# 1b) Metric regression gate: a reduced study + the robustness graphs, scored against the committed
# baseline (reports/baseline/ci.csv, configs/regression.yaml); exit 1 when a metric got worse.
TASC_BUILD_DIR="$BUILD_DIR" bash scripts/regression-gate.sh

# 2) Sanitizers: a second build (tests and the binary, no benchmarks) with -DTASC_SANITIZE=ON.
# TASC_ASAN_EXCLUDE: ctest -E regex of tests left out there because they are slow under ASan
# (they run in the normal pass above); measured times in docs/reliability.md.
ASAN_DIR=${TASC_ASAN_BUILD_DIR:-build-asan}
ASAN_EXCLUDE=${TASC_ASAN_EXCLUDE:-__none__}
TASC_BUILD_DIR="$ASAN_DIR" bash scripts/build.sh \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTASC_SANITIZE=ON -DTASC_BUILD_BENCH=OFF
ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1 \
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --test-dir "$ASAN_DIR" --output-on-failure -j "$(nproc)" -E "$ASAN_EXCLUDE"

# 3) Fuzz smoke run: every libFuzzer target for a few seconds (clang from scripts/install-deps.sh).
if command -v clang++ >/dev/null 2>&1; then
  bash scripts/fuzz.sh "${TASC_FUZZ_SMOKE_S:-10}"
else
  echo "test: clang++ not installed, fuzz smoke run skipped" >&2
fi
