#!/usr/bin/env bash
# Configures and builds tasc (Release) into ${TASC_BUILD_DIR:-build}. Extra args go to cmake.
# TASC_TARGETS (space-separated) builds only those targets, e.g. TASC_TARGETS=tasc for the main
# job; unset builds everything (library, binary, tests, benchmarks).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TASC_BUILD_DIR:-build}
# ccache hits across clones in other folders (CI clones afresh): hash paths relative to here.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
JOBS=${TASC_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
read -r -a TARGETS <<< "${TASC_TARGETS:-}"
cmake --build "$BUILD_DIR" -j "$JOBS" ${TARGETS[@]+--target "${TARGETS[@]}"}
