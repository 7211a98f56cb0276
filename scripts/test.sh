#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, builds, runs the whole test suite (ctest) and the
# metric regression gate, then
# the tests again under AddressSanitizer + UndefinedBehaviorSanitizer and a short fuzz smoke run of
# every parser (docs/reliability.md). Any sanitizer report or fuzz finding fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# 0) Formatting: every tracked C++ file as clang-format 14 leaves it (.clang-format); exit 1 naming
# each file:line that differs (fix: bash scripts/check-format.sh --fix). Two seconds, so it runs first.
bash scripts/check-format.sh
bash scripts/build.sh
BUILD_DIR=${TASC_BUILD_DIR:-build}
# 1a) The independent bag writer of tests/bag (Foxglove's MCAP + ROS 2 CDR, pinned in tests/package.json
# and its lock file; a few seconds). With TASC_REQUIRE_NODE_BAGS=1 those tests fail instead of skipping.
(cd tests && npm ci --no-audit --no-fund --loglevel=error)
export TASC_REQUIRE_NODE_BAGS=1
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"

# 1b) Metric regression gate: a reduced study + the robustness graphs, scored against the committed
# baseline (reports/baseline/ci.csv, configs/regression.yaml); exit 1 when a metric got worse.
TASC_BUILD_DIR="$BUILD_DIR" bash scripts/regression-gate.sh

# 1c) A real Slurm cluster on this machine (scripts/slurm/test-local-cluster.sh, docs/cluster.md):
# a 4-task study array + the dependent merge + score job, then a scancelled and resubmitted task,
# each merged trials.csv checked byte for byte against a single-process run (~45 s).
TASC_BUILD_DIR="$BUILD_DIR" bash scripts/slurm/test-local-cluster.sh

# 2) Sanitizers: a second build with -DTASC_SANITIZE=ON (ASan + UBSan), at -O1 without debug info
# (the fastest build ASan is reliable at), of the binary and the unit tests except the two slowest
# to build and run under ASan (test_synth: the CGAL renderer; test_cli: end-to-end runs, whose
# error paths test_badinput covers under ASan). Both run in the normal pass above.
# TASC_ASAN_EXCLUDE replaces the ctest -E regex below; measured times in docs/reliability.md.
ASAN_DIR=${TASC_ASAN_BUILD_DIR:-build-asan}
# Normal pass only: BagEndToEnd reruns replay and build-graph through the binary (test_cli's ground);
# six tests slow under the sanitizers took 130-625 s each under ASan (2 cores,
# 2026-12-17; 6-33 s in the normal pass), 1536 of the 2268 s of sanitizer test time: Collision's
# winding-number depth over every triangle (HeldMarker, HandPassing), GraspEvidence over every task
# and scene, and ClutterSet's 13 scenes through the CGAL renderer (why test_synth is left out). The
# collision, grasp and grounding code runs instrumented in the other Collision, GraspEvidence,
# Antipodal and perception tests (docs/reliability.md).
ASAN_SLOW='Collision.HeldMarkerEnteringTheMugsOpening|Collision.HandPassingFiveMillimetres|GraspEvidence.EveryActorOf|ClutterSet.HasEveryFailureMode|ClutterSet.MasksPathStands'
ASAN_EXCLUDE=${TASC_ASAN_EXCLUDE:-BagEndToEnd|$ASAN_SLOW}
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
cmake -S . -B "$ASAN_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DTASC_SANITIZE=ON -DTASC_BUILD_BENCH=OFF >/dev/null
ASAN_TARGETS=(tasc test_core test_geometry test_robot test_scene test_trace test_bag test_perception test_grasp test_vlm
              test_graph test_inference test_assist test_metrics test_report test_sim test_badinput)
cmake --build "$ASAN_DIR" -j "${TASC_JOBS:-$(nproc)}" --target "${ASAN_TARGETS[@]}"
ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1 \
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --test-dir "$ASAN_DIR" --output-on-failure -j "$(nproc)" -E "_NOT_BUILT|$ASAN_EXCLUDE"

# 3) Fuzz smoke run: every libFuzzer target for a few seconds (clang from scripts/install-deps.sh).
if command -v clang++ >/dev/null 2>&1; then
  bash scripts/fuzz.sh "${TASC_FUZZ_SMOKE_S:-10}"
else
  echo "test: clang++ not installed, fuzz smoke run skipped" >&2
fi
