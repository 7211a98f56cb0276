#!/usr/bin/env bash
# The metric regression gate run by CI (through scripts/test.sh): a reduced study (the three
# simulation tasks, 10 keyboard users per task and method, all five methods), a reduced
# real-robot study (the three real-tasks, 10 joystick users, teleop / maxent-ioc / tasc) and the robustness
# graphs (geometric grounding, oracle replies), scored and compared with the committed baseline
# reports/baseline/ci.csv under configs/regression.yaml. Exit 1 when a metric regressed.
#   bash scripts/regression-gate.sh                    # check (needs a built tree)
#   bash scripts/regression-gate.sh --write-baseline   # after an intended change: new baseline
# Everything is seeded, so an unchanged tree reproduces the baseline exactly.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TASC_BUILD_DIR:-build}
BIN="$BUILD_DIR/cli/tasc"
OUT=${TASC_GATE_OUT:-$BUILD_DIR/regression-gate}
BASELINE=reports/baseline/ci.csv
mkdir -p "$OUT"
"$BIN" --log-level warn synth --manifest datasets/sim-tasks.json --out "$OUT/sim-tasks" --overwrite
"$BIN" --log-level warn synth --manifest datasets/robustness.json --out "$OUT/robustness" --overwrite
"$BIN" --log-level warn build-graph --dataset "$OUT/robustness" --out "$OUT/graphs" --vlm oracle \
  --segmentation geometric --overwrite
"$BIN" --log-level warn replay --dataset "$OUT/sim-tasks" --users 10 --out "$OUT/study" --overwrite
# The real-robot study at reduced size: 10 joystick users per task and method (the default
# joystick user: the gate checks the code, not the calibration).
"$BIN" --log-level warn synth --manifest datasets/real-tasks.json --out "$OUT/real-tasks" --overwrite
"$BIN" --log-level warn replay --dataset "$OUT/real-tasks" --users 10 --methods teleop,maxent-ioc,tasc \
  --user-model joystick --out "$OUT/study-real" --overwrite
inputs=("$OUT/graphs/relations.csv" "$OUT/study/trials.csv" "$OUT/study-real/trials.csv")
if [[ "${1:-}" == "--write-baseline" ]]; then
  "$BIN" score --in "${inputs[@]}" --out "$OUT/report" --overwrite --write-baseline "$BASELINE"
  echo "regression gate: wrote $BASELINE (commit it with the change that moved the metrics)"
else
  "$BIN" score --in "${inputs[@]}" --out "$OUT/report" --overwrite --baseline "$BASELINE" \
    --tolerances configs/regression.yaml
fi
