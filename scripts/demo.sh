#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job on the bundled
# data. Output goes to ${TASC_OUT:-out}/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${TASC_BUILD_DIR:-build}
OUT=${TASC_OUT:-out}
BIN="$BUILD_DIR/cli/tasc"
mkdir -p "$OUT"
"$BIN" kinematics-demo --out "$OUT/kinematics"
"$BIN" build-graph --dataset tests/data/synth --out "$OUT/graphs" --vlm oracle --segmentation geometric --overwrite
"$BIN" solve-align --graph "$OUT/graphs/marker-mug-oblique/graph.json" --scene tests/data/synth/marker-mug-oblique \
  --out "$OUT/align.csv"
echo "demo: wrote $OUT/kinematics/trajectory.csv, $OUT/graphs/relations.csv (Rel-SR, Rel-RR, Aff-SR), $OUT/align.csv"
