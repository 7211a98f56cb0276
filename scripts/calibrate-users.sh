#!/usr/bin/env bash
# Regenerates the two fitted user profiles, each on simulated teleop (unassisted) trials only and
# each fitted to the paper's unassisted Teleop row of one study (docs/replay.md "Calibration"):
# - configs/users/paper-sim-fitted.yaml: the keyboard user (configs/users/human.yaml's
#   behaviours) fitted to Table I (datasets/calibration/paper-sim-teleop.csv) on sim-tasks;
# - configs/users/paper-real-fitted.yaml: the joystick user (configs/users/human-joystick.yaml)
#   fitted to Table II's success rates and execution times
#   (datasets/calibration/paper-real-teleop.csv) on real-tasks.
# Needs the scenes (made here when missing). The calibration reports go to
# ${TASC_OUT:-out}/calibration/ and ${TASC_OUT:-out}/calibration-real/. Deterministic: the same
# tree gives byte-identical profiles.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TASC_BUILD_DIR:-build}
OUT=${TASC_OUT:-out}
BIN="$BUILD_DIR/cli/tasc"
[ -x "$BIN" ] || TASC_TARGETS=tasc bash scripts/build.sh
for set in sim-tasks real-tasks; do
  if [ ! -d "$OUT/datasets/$set" ]; then
    "$BIN" synth --manifest "datasets/$set.json" --out "$OUT/datasets/$set" --overwrite
  fi
done
start=$(date +%s)
"$BIN" calibrate-user --dataset "$OUT/datasets/sim-tasks" --targets datasets/calibration/paper-sim-teleop.csv \
  --profile configs/users/human.yaml --name "keyboard user fitted to the paper's Teleop row (Table I)" \
  --fit key_translation_step_m:0.003:0.03,hold_mean_s:0.1:2,think_pause_mean_s:0.3:6,think_pause_probability:0.02:0.9 \
  --users 10 --seed 0 --max-evaluations 150 \
  --out "$OUT/calibration" --overwrite >/dev/null
cp "$OUT/calibration/profile.yaml" configs/users/paper-sim-fitted.yaml
echo "calibrate-users: $(( $(date +%s) - start )) s; wrote configs/users/paper-sim-fitted.yaml (report: $OUT/calibration/calibration.md)" >&2
start=$(date +%s)
"$BIN" calibrate-user --dataset "$OUT/datasets/real-tasks" --targets datasets/calibration/paper-real-teleop.csv \
  --profile configs/users/human-joystick.yaml --name "joystick user fitted to the paper's real Teleop row (Table II)" \
  --fit joystick_linear_mps:0.02:0.1,think_pause_mean_s:0.3:10,think_pause_probability:0.02:0.9,hold_mean_s:0.1:2,reaction_time_s:0.1:1 \
  --users 20 --seed 0 --max-evaluations 150 \
  --out "$OUT/calibration-real" --overwrite >/dev/null
cp "$OUT/calibration-real/profile.yaml" configs/users/paper-real-fitted.yaml
echo "calibrate-users: $(( $(date +%s) - start )) s; wrote configs/users/paper-real-fitted.yaml (report: $OUT/calibration-real/calibration.md)" >&2
