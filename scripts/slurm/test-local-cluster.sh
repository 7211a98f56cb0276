#!/usr/bin/env bash
# A real Slurm cluster in the tests (issue 17, docs/cluster.md): starts a single-node cluster on
# localhost from Debian's slurm-wlm and munge (generated slurm.conf, its own munge key, socket and
# ports; slurmctld, slurmd and munged stopped on exit, even on failure), then
#   1. submits a 4-task study array (study.sbatch) plus the dependent merge + score job
#      (merge.sbatch, --dependency=afterok), waits, and checks the merged trials.csv byte for byte
#      against a single-process run of the same study;
#   2. runs the array again, scancels one task once its partial file holds a few trials,
#      resubmits that task, merges again and checks the same identity;
#   2b. requeues a running task (scontrol requeue, as preemption does): it resumes, same identity;
#   3. runs a 2 limit sets x 2 methods sweep through sweep.py and checks both merged groups;
#   4. prints the accounting of the jobs (sacct --completion: jobcomp/filetxt, no slurmdbd).
# Needs root (slurmd launches jobs) and scripts/install-deps.sh's packages.
# TASC_BUILD_DIR: where tasc is built (default build). TASC_SLURM_PORT: slurmctld port (slurmd: +1).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
BIN="$ROOT/${TASC_BUILD_DIR:-build}/cli/tasc"
SLURM_SCRIPTS="$ROOT/scripts/slurm"
PORT=${TASC_SLURM_PORT:-26817}
start_s=$(date +%s)
say() { echo "test-local-cluster [$(( $(date +%s) - start_s )) s]: $*" >&2; }
fail() { say "FAIL: $*"; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "needs root (slurmd launches the jobs)"
[ -x "$BIN" ] || fail "$BIN is not built (scripts/build.sh)"
for exe in munged slurmctld slurmd sbatch squeue scancel sacct scontrol; do
  command -v "$exe" >/dev/null || [ -x "/usr/sbin/$exe" ] || fail "$exe is missing (scripts/install-deps.sh)"
done
export PATH="$PATH:/usr/sbin"

WORK=$(mktemp -d /tmp/tasc-slurm-XXXXXX)
chmod 755 "$WORK"
NODE=$(hostname -s)
export SLURM_CONF="$WORK/slurm.conf"

stop_cluster() {
  local rc=$?
  set +e
  # Jobs still running (a failed check) are cancelled first, so no job outlives its cluster.
  if [ -s "$WORK/slurmctld.pid" ]; then
    scancel --quiet --user=root 2>/dev/null
    for _ in $(seq 50); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  for pidfile in "$WORK/slurmd.pid" "$WORK/slurmctld.pid" "$WORK/munged.pid"; do
    [ -s "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    kill "$pid" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
  done
  if [ "$rc" -ne 0 ]; then
    for log in slurmctld.log slurmd.log munged.log; do
      [ -f "$WORK/$log" ] && { echo "---- last lines of $log" >&2; tail -n 15 "$WORK/$log" >&2; }
    done
    for out in "$WORK"/jobs/*.out; do
      [ -f "$out" ] && { echo "---- $(basename "$out")" >&2; tail -n 5 "$out" >&2; }
    done
  fi
  rm -rf "$WORK"
  say "cluster stopped (exit $rc)"
  exit "$rc"
}
trap stop_cluster EXIT
trap 'exit 130' INT TERM

# ---- munge: its own key, socket and files under $WORK (the machine's munged is left alone)
dd if=/dev/urandom of="$WORK/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge.key"
munged --force --key-file="$WORK/munge.key" --socket="$WORK/munge.sock" --pid-file="$WORK/munged.pid" \
  --log-file="$WORK/munged.log" --seed-file="$WORK/munge.seed"

# ---- slurm.conf for this one node
mkdir -p "$WORK/state" "$WORK/spool" "$WORK/jobs"
cat > "$SLURM_CONF" <<CONF
ClusterName=tasclocal
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$WORK/munge.sock
CredType=cred/munge
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
MinJobAge=600
KillWait=5
# No slurmdbd: the job completion log is the accounting (sacct --completion reads it).
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$WORK/jobcomp.txt
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=4000 State=UNKNOWN
PartitionName=local Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -i
slurmd -N "$NODE"
for _ in $(seq 100); do
  state=$(sinfo -h -N -o %T 2>/dev/null | head -n 1)
  [ "$state" = idle ] && break
  sleep 0.2
done
[ "$state" = idle ] || fail "the node did not come up (state '$state')"
say "cluster up: slurmctld :$PORT, slurmd :$((PORT + 1)), node $NODE idle, $(nproc) CPUs"

# ---- the study: 3 fixture tasks x 5 methods x 12 users = 180 trials, 4 shards
STUDY=(--dataset "$ROOT/tests/data/synth" --users 12 --timeout-s 30 --seed 7)
SHARDS=4
"$BIN" --log-level warn replay "${STUDY[@]}" --threads 1 --out "$WORK/single"
say "single-process run: $(($(wc -l < "$WORK/single/trials.csv") - 1)) trials"

submit_array() {  # $1: study folder; prints the array job id
  sbatch --parsable --array=0-$((SHARDS - 1)) --chdir="$WORK/jobs" --output="$WORK/jobs/study-%A_%a.out" \
    --export=ALL,TASC_BIN="$BIN" "$SLURM_SCRIPTS/study.sbatch" "$1" "${STUDY[@]}"
}
submit_merge() {  # $1: study folder, $2: dependency; prints the job id
  sbatch --parsable --dependency="afterok:$2" --chdir="$WORK/jobs" --output="$WORK/jobs/merge-%j.out" \
    --export=ALL,TASC_BIN="$BIN" "$SLURM_SCRIPTS/merge.sbatch" study "$1" "$SHARDS"
}
wait_for() {  # job ids...: until none is pending or running (at most 240 s)
  for _ in $(seq 1200); do
    [ -z "$(squeue -h -j "$(IFS=,; echo "$*")" -o %i 2>/dev/null)" ] && return 0
    sleep 0.2
  done
  fail "jobs $* did not finish in 240 s"
}
job_state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
check_identity() {  # $1: study folder
  cmp "$1/merged/trials.csv" "$WORK/single/trials.csv" || fail "$1/merged/trials.csv differs from the single-process run"
  [ -f "$1/report/summary.md" ] || fail "the merge job wrote no $1/report/summary.md"
  say "$1/merged/trials.csv is byte-identical to the single-process run ($(wc -c < "$1/merged/trials.csv") bytes)"
}

# ---- 1. the array and the dependent merge + score job
array=$(submit_array "$WORK/a")
merge=$(submit_merge "$WORK/a" "$array")
say "submitted study array $array (4 tasks) and merge job $merge (afterok:$array)"
wait_for "$array" "$merge"
[ "$(job_state "$merge")" = COMPLETED ] || fail "merge job $merge ended $(job_state "$merge")"
check_identity "$WORK/a"

# ---- 2. scancel one task mid-run, resubmit it, merge again
array2=$(submit_array "$WORK/b")
victim="${array2}_1"
partial="$WORK/b/shard-1.partial/trials.csv"
for _ in $(seq 1200); do
  [ -f "$partial" ] && [ "$(wc -l < "$partial")" -ge 4 ] && break
  sleep 0.05
done
[ -f "$partial" ] || fail "task $victim wrote no partial file"
scancel "$victim"
wait_for "$array2"
kept=$(($(wc -l < "$partial") - 1))
[ -f "$WORK/b/shard-1/trials.csv" ] && fail "task $victim finished before it was cancelled"
say "scancelled task $victim with $kept trials in its partial file; array state: $(job_state "$victim")"
resubmitted=$(sbatch --parsable --array=1 --chdir="$WORK/jobs" --output="$WORK/jobs/study-%A_%a.out" \
  --export=ALL,TASC_BIN="$BIN",TASC_SHARDS="$SHARDS" "$SLURM_SCRIPTS/study.sbatch" "$WORK/b" "${STUDY[@]}")
merge2=$(submit_merge "$WORK/b" "$resubmitted")
say "resubmitted task 1 as $resubmitted, merge job $merge2 (afterok:$resubmitted)"
wait_for "$resubmitted" "$merge2"
[ "$(job_state "$merge2")" = COMPLETED ] || fail "merge job $merge2 ended $(job_state "$merge2")"
grep -q "resuming" "$WORK"/jobs/study-"${resubmitted}"_1.out || fail "the resubmitted task did not resume"
check_identity "$WORK/b"

# ---- 2b. preemption: `scontrol requeue` kills a running task and queues it again with the same
# array variables (what PreemptMode=REQUEUE and a node failure with --requeue do); it resumes
array3=$(submit_array "$WORK/c")
merge3=$(submit_merge "$WORK/c" "$array3")
partial="$WORK/c/shard-2.partial/trials.csv"
for _ in $(seq 1200); do
  [ -f "$partial" ] && [ "$(wc -l < "$partial")" -ge 4 ] && break
  sleep 0.05
done
[ -f "$partial" ] || fail "task ${array3}_2 wrote no partial file"
scontrol requeue "${array3}_2"
requeued_s=$(date +%s)
# Slurm holds a requeued job back for a while (its begin time moves ~2 minutes ahead); a real
# preemption waits the same. The test moves it to now once the job is pending again, but not
# within the second of the requeue: slurmd refuses a job credential created no later than the
# second its job's credential was revoked (slurm_cred_revoked: ctime <= revoked, whole seconds),
# so a relaunch in that second fails the task with "Job credential revoked" (seen once under
# load in session 14's CI: 0.6 s between the requeue and the relaunch).
for _ in $(seq 100); do
  if [ "$(job_state "${array3}_2")" = PENDING ]; then
    while [ "$(date +%s)" -le $((requeued_s + 1)) ]; do sleep 0.1; done
    scontrol update JobId="${array3}_2" StartTime=now 2>/dev/null && break
  fi
  sleep 0.1
done
say "requeued running task ${array3}_2 with $(($(wc -l < "$partial") - 1)) trials in its partial file"
wait_for "$array3" "$merge3"
[ "$(job_state "$merge3")" = COMPLETED ] || fail "merge job $merge3 ended $(job_state "$merge3")"
grep -q "resuming" "$WORK"/jobs/study-"${array3}"_2.out || fail "the requeued task did not resume"
check_identity "$WORK/c"

# ---- 3. a sweep: 2 limit sets x 2 methods (sweep.py), 2 shards per cell, one merge + score per
# limit set; each merged trials.csv against a single-process run of both methods
cat > "$WORK/grid.yaml" <<GRID
dataset: $ROOT/tests/data/synth
out: $WORK/sweep
users: 2
seed: 3
shards: 2
replay_args: [--timeout-s, "30"]
sbatch_args: [--chdir=$WORK/jobs, "--output=$WORK/jobs/sweep-%A_%a.out", "--export=ALL,TASC_BIN=$BIN"]
grid:
  limits: [conservative, hardware]
  methods: [teleop, tasc]
GRID
PY=python3  # one that has PyYAML (Debian's python3-yaml is for /usr/bin/python3)
python3 -c 'import yaml' 2>/dev/null || PY=/usr/bin/python3
TASC_BIN="$BIN" "$PY" "$SLURM_SCRIPTS/sweep.py" "$WORK/grid.yaml" > "$WORK/sweep.txt"
sweep_jobs=$(grep -o -- '-> job [0-9]*' "$WORK/sweep.txt" | awk '{ print $3 }' | paste -sd' ')
[ "$(echo "$sweep_jobs" | wc -w)" -eq 6 ] || fail "the sweep submitted '$sweep_jobs', expected 4 arrays + 2 merge jobs"
say "sweep submitted jobs $sweep_jobs (4 arrays of 2 tasks, 2 merge + score jobs)"
# shellcheck disable=SC2086
wait_for $sweep_jobs
for limits in conservative hardware; do
  "$BIN" --log-level error replay --dataset "$ROOT/tests/data/synth" --users 2 --seed 3 --timeout-s 30 \
    --methods teleop,tasc --limits "$limits" --out "$WORK/sweep-single-$limits"
  cmp "$WORK/sweep/$limits/merged/trials.csv" "$WORK/sweep-single-$limits/trials.csv" ||
    fail "sweep $limits: merged trials.csv differs from the single-process run"
  [ -f "$WORK/sweep/$limits/report/summary.md" ] || fail "sweep $limits: no report"
done
say "sweep: both limit sets' merged trials.csv are byte-identical to single-process runs"

# ---- 4. accounting. Without slurmdbd, sacct --completion reads the job completion log
# (jobcomp/filetxt). Slurm 22.05's sacct does not parse the log's ArrayJobId/ArrayTaskId fields
# (it warns "Unknown type" once per array task; those warnings are dropped here), so the log's
# own lines follow, with the array task of every job.
say "sacct --completion (jobcomp/filetxt, every job of this run):"
sacct --completion --format=JobID,JobName,Partition,NCPUS,State,ExitCode,Start,End,Elapsed,NodeList 2>&1 |
  grep -v "Unknown type Array"
say "the job completion log ($WORK/jobcomp.txt), one line per job:"
awk '{ for (i = 1; i <= NF; i++) { split($i, kv, "="); f[kv[1]] = substr($i, length(kv[1]) + 2) }
       task = ("ArrayJobId" in f) ? f["ArrayJobId"] "_" f["ArrayTaskId"] : "-"
       printf "%-6s %-8s %-11s %-10s %-7s %s %s\n", f["JobId"], task, f["Name"], f["JobState"], f["ExitCode"], f["StartTime"], f["EndTime"]
       delete f }' "$WORK/jobcomp.txt"
say "PASS: 2 arrays x 4 tasks, 2 merge + score jobs, 1 scancel + resubmission, 1 requeue, a 2 x 2 sweep"
