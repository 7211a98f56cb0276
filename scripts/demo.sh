#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job on the bundled
# data: regenerate the scenes from datasets/*.json, build their interaction graphs (oracle
# replies; given masks, then geometric grounding), run the simulated user study for every method
# and task, and score it all into a report. Output goes to ${TASC_OUT:-out}/ (report: out/report).
# TASC_USERS (default 50) sets the simulated users per task and method; TASC_SWEEP_USERS (default
# 20) those of each study of the user-skill sweep.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# The main job runs only the binary: build that target, not the tests and benchmarks (test.sh does).
TASC_TARGETS=tasc bash scripts/build.sh
BUILD_DIR=${TASC_BUILD_DIR:-build}
OUT=${TASC_OUT:-out}
USERS=${TASC_USERS:-50}
SWEEP_USERS=${TASC_SWEEP_USERS:-20}
FITTED=configs/users/paper-sim-fitted.yaml
# The joystick user of the real-robot study (issue 19): fitted to the paper's Teleop row of its
# real study (scripts/calibrate-users.sh); the default joystick user when the file is absent.
REAL_PROFILE=configs/users/paper-real-fitted.yaml
BIN="$BUILD_DIR/cli/tasc"
mkdir -p "$OUT"
start=$(date +%s)
step() { echo "main job [$(( $(date +%s) - start )) s]: $*" >&2; }

step "1/7 FR3 kinematics check (differential-IK square)"
"$BIN" kinematics-demo --out "$OUT/kinematics"
step "2/7 scenes: robustness (3, 6, 10 objects x 10), the three simulation tasks and the three real-robot tasks (x 10)"
"$BIN" synth --manifest datasets/robustness.json --out "$OUT/datasets/robustness" --overwrite
"$BIN" synth --manifest datasets/sim-tasks.json --out "$OUT/datasets/sim-tasks" --overwrite
"$BIN" synth --manifest datasets/real-tasks.json --out "$OUT/datasets/real-tasks" --overwrite
step "3/7 interaction graphs, oracle replies: given masks, then geometric grounding"
"$BIN" build-graph --dataset "$OUT/datasets/robustness" --out "$OUT/graphs/robustness-masks" --vlm oracle \
  --segmentation masks --overwrite
"$BIN" build-graph --dataset "$OUT/datasets/robustness" --out "$OUT/graphs/robustness" --vlm oracle \
  --segmentation geometric --overwrite
"$BIN" build-graph --dataset "$OUT/datasets/sim-tasks" --out "$OUT/graphs/sim-tasks" --vlm oracle \
  --segmentation masks --overwrite
step "4/7 target orientations of one scene's constrained edges"
mkdir -p "$OUT/align"
"$BIN" solve-align --graph "$OUT/graphs/robustness/n06-00/graph.json" --scene "$OUT/datasets/robustness/n06-00" \
  --out "$OUT/align/align.csv"
step "5/7 simulated user study: $USERS keyboard users x 3 tasks x 5 methods"
"$BIN" replay --dataset "$OUT/datasets/sim-tasks" --users "$USERS" --out "$OUT/study" --overwrite
step "5/7 the same study with the user fitted to the paper's Teleop row ($FITTED), then the user-skill sweep"
t0=$(date +%s)
"$BIN" replay --dataset "$OUT/datasets/sim-tasks" --users "$USERS" --user-profile "$FITTED" --out "$OUT/study-fitted" \
  --overwrite
step "5/7 fitted-profile study: $(( $(date +%s) - t0 )) s wall (scene preparation included)"
profile_studies=(--profile-study "default=$OUT/study/trials.csv" --profile-study "fitted=$OUT/study-fitted/trials.csv")
for group in speed pause precision; do
  for factor in 0.5 2; do
    "$BIN" replay --dataset "$OUT/datasets/sim-tasks" --users "$SWEEP_USERS" --user-profile "$FITTED" \
      --user-skill "$group=$factor" --out "$OUT/sweep/$group-x$factor" --overwrite
    profile_studies+=(--profile-study "fitted $group x$factor=$OUT/sweep/$group-x$factor/trials.csv")
  done
done
real_user=(--user-model joystick)
real_note="real-robot study (real-tasks): the default joystick user (configs/users/default.yaml with model joystick), not calibrated: configs/users/paper-real-fitted.yaml is absent (scripts/calibrate-users.sh makes it; docs/replay.md)"
if [ -f "$REAL_PROFILE" ]; then
  real_user=(--user-profile "$REAL_PROFILE")
  real_note="real-robot study (real-tasks): joystick user $REAL_PROFILE, fitted to the paper's real Teleop row only (success rate and execution time, scripts/calibrate-users.sh; the fit misses every target by more than 10 %: open-drawer too fast, scale-fruits too slow); collisions off. Residuals, the collisions-on table and where the study disagrees with the paper (TASC is not more successful than Teleop; open-drawer: TASC's least-rotation grasp candidate is one the world rejects on 4 of 10 layouts): docs/replay.md, 'The real-robot study'"
fi
step "5/7 the real-robot study: $USERS joystick users x 3 tasks (real-tasks) x teleop, maxent-ioc, tasc (${real_user[*]})"
t0=$(date +%s)
"$BIN" replay --dataset "$OUT/datasets/real-tasks" --users "$USERS" --methods teleop,maxent-ioc,tasc "${real_user[@]}" \
  --out "$OUT/study-real" --overwrite
step "5/7 real-robot study: $(( $(date +%s) - t0 )) s wall (scene preparation included)"
step "6/7 one traced TASC trial on marker-mug, and goal inference over it"
"$BIN" replay --dataset "$OUT/datasets/sim-tasks" --tasks marker-mug --methods tasc --users 1 --traces \
  --out "$OUT/trial" --overwrite
trace=$(ls "$OUT"/trial/traces/*.csv | head -n 1)
scene=$(basename "$trace" | awk -F__ '{ gsub("_", "-", $3); print $3 }')
"$BIN" infer --graph "$OUT/graphs/sim-tasks/$scene/graph.json" --trace "$trace" --rationality 10 \
  --out "$OUT/inference" --overwrite
step "7/7 score: tables, paired statistics, plots"
"$BIN" score --in "$OUT/graphs/robustness/relations.csv" "$OUT/study/trials.csv" "$OUT/study-real/trials.csv" \
  "$OUT/inference/posterior.csv" \
  "$OUT/align/align.csv" --note "$real_note" --reference teleop --reference tasc-minus "${profile_studies[@]}" --out "$OUT/report" --overwrite
step "done: the report is $OUT/report/summary.md (tables: $OUT/report/*.csv, plots: $OUT/report/plots/)"
echo "$OUT/report/summary.md"
