#!/usr/bin/env bash
# Regenerates configs/users/paper-sim-fitted.yaml: the keyboard user (configs/users/human.yaml's
# behaviours) fitted to the paper's unassisted Teleop row (datasets/calibration/paper-sim-teleop.csv)
# on simulated teleop trials only (docs/replay.md "Calibration"). Needs the sim-tasks scenes
# (made here when missing). The calibration report goes to ${TASC_OUT:-out}/calibration/.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TASC_BUILD_DIR:-build}
OUT=${TASC_OUT:-out}
BIN="$BUILD_DIR/cli/tasc"
[ -x "$BIN" ] || TASC_TARGETS=tasc bash scripts/build.sh
if [ ! -d "$OUT/datasets/sim-tasks" ]; then
  "$BIN" synth --manifest datasets/sim-tasks.json --out "$OUT/datasets/sim-tasks" --overwrite
fi
start=$(date +%s)
"$BIN" calibrate-user --dataset "$OUT/datasets/sim-tasks" --targets datasets/calibration/paper-sim-teleop.csv \
  --profile configs/users/human.yaml --name "keyboard user fitted to the paper's Teleop row (Table I)" \
  --fit key_translation_step_m:0.003:0.03,hold_mean_s:0.1:2,think_pause_mean_s:0.3:6,think_pause_probability:0.02:0.9 \
  --users 10 --seed 0 --max-evaluations 150 \
  --out "$OUT/calibration" --overwrite >/dev/null
cp "$OUT/calibration/profile.yaml" configs/users/paper-sim-fitted.yaml
echo "calibrate-users: $(( $(date +%s) - start )) s; wrote configs/users/paper-sim-fitted.yaml (report: $OUT/calibration/calibration.md)" >&2
