#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time and prints executions and coverage per target.
#   scripts/fuzz.sh [seconds per target, default 60] [target name regex, default all]
# Builds build-fuzz (clang + libFuzzer, -DTASC_FUZZ=ON) if needed, assembles each target's seed
# corpus from the test fixtures (tests/data, datasets/) and fuzz/seeds/ into
# build-fuzz/corpus/<target> (inputs the fuzzer finds are kept there across runs), and runs the
# targets one at a time. Crashes, leaks and timeouts land in build-fuzz/artifacts/; the script
# exits non-zero when any target found one. docs/reliability.md explains how to reproduce them.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-60}
ONLY=${2:-.}
BUILD_DIR=${TASC_FUZZ_BUILD_DIR:-build-fuzz}

if ! command -v clang++ >/dev/null 2>&1; then
  echo "fuzz: clang++ not found (scripts/install-deps.sh installs clang and libclang-rt-14-dev)" >&2
  exit 1
fi
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTASC_FUZZ=ON -DTASC_BUILD_TESTS=OFF -DTASC_BUILD_BENCH=OFF >/dev/null
fi
# TASC_FUZZ_NO_BUILD=1 runs the binaries as they are (e.g. while the tree is being edited).
if [ "${TASC_FUZZ_NO_BUILD:-0}" != 1 ]; then
  cmake --build "$BUILD_DIR" -j "$(nproc)" --target fuzz_all
fi

# Seeds of a target: fixture files (copied, never modified) and fuzz/seeds/<name>/.
seeds() {
  case "$1" in
    fuzz_csv) find tests/data fuzz/seeds -name '*.csv' ;;
    fuzz_json) find tests/data fuzz/seeds datasets -name '*.json' ;;
    fuzz_scene_json) find tests/data -name scene.json ;;
    fuzz_plain_intrinsics) find fuzz/seeds/plain_intrinsics -type f ;;
    fuzz_bop_camera) find fuzz/seeds/bop_camera -type f ;;
    fuzz_png) find tests/data -name '*.png' -size -40k ;;
    fuzz_trace_csv) find fuzz/seeds/trace_csv -type f ;;
    fuzz_tasc_recording) find tests/data/traces -name '*.csv' ;;
    fuzz_cdr) find fuzz/seeds/cdr -type f ;;
    fuzz_mcap) find tests/data/bags -name '*.mcap' ;;
    fuzz_graph_json) find fuzz/seeds/graph_json -type f ;;
    fuzz_vlm_scene_reply) find fuzz/seeds/vlm_scene_reply -type f ;;
    fuzz_vlm_constraint_reply) find fuzz/seeds/vlm_constraint_reply -type f ;;
    fuzz_grasps_csv) find tests/data/grasps -name '*.csv' ;;
    fuzz_grasps_json) find tests/data/grasps fuzz/seeds/grasps_json -name '*.json' ;;
    fuzz_synth_manifest) find datasets fuzz/seeds/synth_manifest -name '*.json' ;;
    fuzz_score_csv) find fuzz/seeds/score_csv -type f ;;
    fuzz_score_gate) find configs fuzz/seeds/score_gate -name '*.yaml' -o -name '*.csv' ;;
    *) echo "fuzz: no seeds listed for $1 (add it to scripts/fuzz.sh)" >&2; return 1 ;;
  esac
  # Regression inputs from earlier findings, filed by target (tests/data/bad/fuzz/<target>/).
  if [ -d "tests/data/bad/fuzz/$1" ]; then find "tests/data/bad/fuzz/$1" -type f; fi
}
dict_of() {
  case "$1" in
    fuzz_png) echo fuzz/dicts/png.dict ;;
    fuzz_cdr | fuzz_mcap) echo fuzz/dicts/bag.dict ;;
    fuzz_csv | fuzz_trace_csv | fuzz_tasc_recording | fuzz_grasps_csv | fuzz_vlm_* | fuzz_score_*) echo fuzz/dicts/text.dict ;;
    *) echo fuzz/dicts/json.dict ;;
  esac
}

# A sanitizer report is a finding: stop at the first one, no recovery.
export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
mkdir -p "$BUILD_DIR/artifacts" "$BUILD_DIR/logs"
failed=0
printf '%-28s %8s %12s %8s %8s %s\n' target seconds executions cov ft result
while read -r t; do
  [ -n "$t" ] || continue
  [[ "$t" =~ $ONLY ]] || continue
  corpus="$BUILD_DIR/corpus/$t"
  mkdir -p "$corpus"
  seeds "$t" | while read -r f; do cp -n "$f" "$corpus/seed-$(echo "$f" | tr '/' '_')"; done
  log="$BUILD_DIR/logs/$t.log"
  status=ok
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb: a reader allocating 2 GB is a bug.
  if ! "$BUILD_DIR/fuzz/$t" "$corpus" -dict="$(dict_of "$t")" -max_total_time="$SECONDS_PER_TARGET" \
      -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$BUILD_DIR/artifacts/$t-" >"$log" 2>&1; then
    status="FAILED (see $log)"
    failed=1
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || echo "?")
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || echo "?")
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*' || echo "?")
  printf '%-28s %8s %12s %8s %8s %s\n' "$t" "$SECONDS_PER_TARGET" "${execs:-?}" "${cov:-?}" "${ft:-?}" "$status"
done <"$BUILD_DIR/fuzz_targets.txt"
exit $failed
