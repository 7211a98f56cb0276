#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job on the bundled
# data (the dataset manifests under datasets/). Output goes to ${TASC_OUT:-out}/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${TASC_BUILD_DIR:-build}
OUT=${TASC_OUT:-out}
BIN="$BUILD_DIR/cli/tasc"
mkdir -p "$OUT"
# 1. FR3 kinematics: a differential-IK square.
"$BIN" kinematics-demo --out "$OUT/kinematics"
# 2. The clutter study's scenes (3, 6, 10 objects x 10), regenerated from the manifest.
"$BIN" synth --manifest datasets/robustness.json --out "$OUT/datasets/robustness" --overwrite
# 3. Their interaction graphs: geometric grounding + oracle VLM, scored against the ground truth.
"$BIN" build-graph --dataset "$OUT/datasets/robustness" --out "$OUT/graphs" --vlm oracle \
  --segmentation geometric --overwrite
# 4. The target orientations of one scene's constrained edges.
"$BIN" solve-align --graph "$OUT/graphs/n06-00/graph.json" --scene "$OUT/datasets/robustness/n06-00" \
  --out "$OUT/align.csv"
echo "demo: wrote $OUT/kinematics/trajectory.csv, $OUT/graphs/relations.csv (Rel-SR, Rel-RR, Aff-SR), $OUT/align.csv"
tail -n 1 "$OUT/graphs/relations.csv" | awk -F, '{ printf "demo: %s: Rel-SR %s, Aff-SR %s, mean Rel-RR %.3f\n", $3, $7, $8, $6 }'
