#!/usr/bin/env bash
# Regenerates every dataset listed under datasets/*.json into ${1:-out/datasets}/<name>/<scene id>/
# (existing scenes are replaced). Needs a built tasc binary: ${TASC_BIN:-${TASC_BUILD_DIR:-build}/cli/tasc}.
# Threads: ${TASC_JOBS:-all cores}; the files do not depend on it.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/datasets}
BIN=${TASC_BIN:-${TASC_BUILD_DIR:-build}/cli/tasc}
JOBS=${TASC_JOBS:-0}
if [ ! -x "$BIN" ]; then
  echo "make-datasets: no tasc binary at $BIN (run scripts/build.sh, or set TASC_BIN)" >&2
  exit 1
fi
for manifest in datasets/*.json; do
  name=$(basename "$manifest" .json)
  start=$(date +%s.%N)
  "$BIN" synth --manifest "$manifest" --out "$OUT/$name" --threads "$JOBS" --overwrite
  end=$(date +%s.%N)
  awk -v n="$name" -v s="$start" -v e="$end" 'BEGIN { printf "make-datasets: %s in %.1f s\n", n, e - s }' >&2
done
echo "make-datasets: wrote $OUT" >&2
