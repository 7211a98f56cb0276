# An example sweep grid for scripts/slurm/sweep.py (docs/cluster.md, "Sweeps"): the paper's three
# simulation tasks, 2 limit sets x 5 methods = 10 cells of 1000 users per task and method,
# 30 000 trials each, 300 000 in all, in 10 x 8 array tasks.
dataset: out/datasets/sim-tasks
out: sweeps/example
users: 1000
seed: 0
shards: 8
replay_args: [--timeout-s, "120"]
sbatch_args: [--time=04:00:00]
grid:
  limits: [conservative, hardware]
  methods: [teleop, tasc, tasc-minus, vosa, maxent-ioc]
  # profiles: [novice, expert]   # tasc replay --user-profile (issue 14), once the binary has it
