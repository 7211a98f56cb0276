# A 10^5-trial sweep for scripts/slurm/sweep.py (docs/cluster.md, "A 10^5-trial sweep"): the
# paper's three simulation tasks, 2 limit sets x 5 methods = 10 cells of 3334 users per task and
# method (10 002 trials each, 100 020 in all), 4 array tasks per cell, one merge + score job per
# limit set.
dataset: out/datasets/sim-tasks
out: sweeps/example
users: 3334
seed: 0
shards: 4
replay_args: [--timeout-s, "120"]
sbatch_args: [--time=01:00:00]
grid:
  limits: [conservative, hardware]
  methods: [teleop, tasc, tasc-minus, vosa, maxent-ioc]
  # profiles: [novice, expert]   # tasc replay --user-profile (issue 14), once the binary has it
