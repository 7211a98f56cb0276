#!/usr/bin/env bash
# The dependent job after an array (docs/cluster.md): merges the shards' outputs, then scores.
#
#   sbatch --dependency=afterok:<array job id> scripts/slurm/merge.sbatch study OUT N [tasc score arguments...]
#   sbatch --dependency=afterok:<array job id> scripts/slurm/merge.sbatch graphs OUT N
#
# study:  OUT/shard-*/trials.csv and OUT/*/shard-*/trials.csv (a sweep's methods; N in all)
#         -> OUT/merged/trials.csv -> tasc score -> OUT/report/
# graphs: OUT/relations.shard-*-of-N.csv     -> OUT/relations.csv
# Fails (exit 1) when fewer than N shard files exist, so a lost shard is never merged away.
# TASC_BIN: the tasc binary (default: tasc on PATH).
#SBATCH --job-name=tasc-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=tasc-merge-%j.out
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: sbatch --dependency=afterok:<job> $0 study|graphs OUT N [tasc score arguments...]" >&2
  exit 2
fi
KIND=$1
OUT=$2
N=$3
shift 3
TASC_BIN=${TASC_BIN:-tasc}
shopt -s nullglob
case "$KIND" in
  study)
    files=("$OUT"/shard-*/trials.csv "$OUT"/*/shard-*/trials.csv)
    ;;
  graphs)
    files=("$OUT"/relations.shard-*-of-"$N".csv)
    ;;
  *)
    echo "merge.sbatch: unknown kind '$KIND' (study or graphs)" >&2
    exit 2
    ;;
esac
if [ "${#files[@]}" -ne "$N" ]; then
  echo "merge.sbatch: expected $N shard outputs in $OUT, found ${#files[@]}" >&2
  exit 1
fi
if [ "$KIND" = graphs ]; then
  exec "$TASC_BIN" build-graph --merge "${files[@]}" --out "$OUT"
fi
"$TASC_BIN" replay --merge "${files[@]}" --out "$OUT/merged" --overwrite
"$TASC_BIN" score --in "$OUT/merged/trials.csv" --out "$OUT/report" --overwrite --gnuplot none "$@"
