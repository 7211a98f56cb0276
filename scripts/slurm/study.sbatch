#!/usr/bin/env bash
# One shard of a simulated user study per array task (docs/cluster.md).
#
#   sbatch --array=0-$((N-1)) scripts/slurm/study.sbatch OUT [tasc replay arguments...]
#
# Task t writes OUT/shard-<t>/ (trials.csv, run.json) with `tasc replay --shard auto`, which takes
# its part of the plan from SLURM_ARRAY_TASK_ID/_MIN/_COUNT. A task that is killed (scancel,
# preemption, time limit, node failure) resumes from OUT/shard-<t>.partial/ when it runs again
# (requeue or resubmission with the same arguments); a task whose shard is already finished
# exits at once. To resubmit only some tasks of an N-task array 0..N-1 (a new array whose own
# _MIN/_COUNT differ), give the full count: sbatch --array=1,3 --export=ALL,TASC_SHARDS=N ...
# TASC_BIN: the tasc binary (default: tasc on PATH).
#SBATCH --job-name=tasc-study
#SBATCH --cpus-per-task=1
#SBATCH --mem=400M
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=tasc-study-%A_%a.out
set -euo pipefail
if [ $# -lt 1 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "usage: sbatch --array=0-<N-1> $0 OUT [tasc replay arguments...]" >&2
  exit 2
fi
OUT=$1
shift
TASC_BIN=${TASC_BIN:-tasc}
shard_out="$OUT/shard-$SLURM_ARRAY_TASK_ID"
if [ -f "$shard_out/trials.csv" ]; then
  echo "study.sbatch: $shard_out/trials.csv is already written; nothing to do" >&2
  exit 0
fi
if [ -n "${TASC_SHARDS:-}" ]; then  # a partial resubmission of the array 0..TASC_SHARDS-1
  export SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_COUNT=$TASC_SHARDS
fi
mkdir -p "$OUT"
exec "$TASC_BIN" replay "$@" --shard auto --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$shard_out"
