#!/usr/bin/env bash
# One shard of a dataset's interaction-graph build per array task (docs/cluster.md).
#
#   sbatch --array=0-$((N-1)) scripts/slurm/build-graph.sbatch DATASET OUT [tasc build-graph arguments...]
#
# Task t builds every N-th scene folder of DATASET (sorted), from the t-th, into OUT/<scene>/
# and writes OUT/relations.shard-<i>-of-<N>.csv; merge.sbatch graphs OUT N joins them into
# OUT/relations.csv. Each scene folder appears whole (staging folder), so a killed task rerun
# with --overwrite rebuilds only its own scenes. TASC_BIN: the tasc binary (default: tasc on PATH).
#SBATCH --job-name=tasc-graphs
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=tasc-graphs-%A_%a.out
set -euo pipefail
if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=0-<N-1> $0 DATASET OUT [tasc build-graph arguments...]" >&2
  exit 2
fi
DATASET=$1
OUT=$2
shift 2
TASC_BIN=${TASC_BIN:-tasc}
exec "$TASC_BIN" build-graph --dataset "$DATASET" --out "$OUT" --shard auto --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --overwrite "$@"
