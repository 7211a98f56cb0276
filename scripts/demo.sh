#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, builds, and runs the main job on the bundled
# data. Output goes to ${TASC_OUT:-out}/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR=${TASC_BUILD_DIR:-build}
OUT=${TASC_OUT:-out}
mkdir -p "$OUT"
"$BUILD_DIR/cli/tasc" kinematics-demo --out "$OUT/kinematics"
echo "demo: wrote $OUT/kinematics/trajectory.csv"
