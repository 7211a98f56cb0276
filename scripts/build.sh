#!/usr/bin/env bash
# Configures and builds tasc (Release) into ${TASC_BUILD_DIR:-build}. Extra args go to cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TASC_BUILD_DIR:-build}
# ccache hits across clones in other folders (CI clones afresh): hash paths relative to here.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
JOBS=${TASC_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
