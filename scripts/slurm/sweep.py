#!/usr/bin/env python3
"""Sweep driver (docs/cluster.md, "Sweeps"): expands a small YAML grid of user profiles x limit
sets x methods into Slurm job arrays, one array per grid cell (study.sbatch, `tasc replay --shard
auto`), and one dependent merge + score job per (profile, limit set) that waits for all of its
methods' arrays (merge.sbatch, --dependency=afterok:...), so that score compares the methods on
the same simulated users (paired).

    python3 scripts/slurm/sweep.py GRID.yaml [--dry-run] [--sbatch-arg=ARG ...]

GRID.yaml (configs/sweep-example.yaml):
    dataset: out/datasets/sim-tasks     # scene folders with ground truth
    out: sweeps/example                 # <out>/<profile>/<limits>/<method>/shard-<t>/
    users: 100                          # per task and method (tasc replay --users)
    seed: 0
    shards: 4                           # array tasks per cell
    tasks: [marker-mug]                 # optional (default: every task of the dataset)
    replay_args: [--timeout-s, "120"]   # optional, given to every tasc replay
    sbatch_args: [--partition=short]    # optional, given to every sbatch
    score_args: []                      # optional, given to tasc score
    grid:
      limits: [conservative, hardware]  # FR3 joint limit sets (tasc replay --limits)
      methods: [teleop, tasc, vosa]
      profiles: [novice, expert]        # optional: tasc replay --user-profile (issue 14), when
                                        # the binary has that flag; leave out otherwise

Prints every sbatch command and the job ids; --dry-run prints the commands only. Exit 2 on a
malformed grid (one line naming the key).
"""
import argparse
import os
import shlex
import subprocess
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
KEYS = {"dataset", "out", "users", "seed", "shards", "tasks", "replay_args", "sbatch_args", "score_args", "grid"}
GRID_KEYS = {"limits", "methods", "profiles"}


def bad(grid_file, key, problem):
    print(f"sweep: {grid_file}: {key}: {problem}", file=sys.stderr)
    sys.exit(2)


def string_list(grid_file, key, value, required):
    if value is None and not required:
        return []
    if not isinstance(value, list) or not value or not all(isinstance(v, (str, int, float)) for v in value):
        bad(grid_file, key, "expected a non-empty list of names")
    return [str(v) for v in value]


def load_grid(grid_file):
    try:
        with open(grid_file, encoding="utf-8") as f:
            g = yaml.safe_load(f)
    except OSError as e:
        bad(grid_file, "file", e.strerror)
    except yaml.YAMLError as e:
        bad(grid_file, "syntax", str(e).replace("\n", " "))
    if not isinstance(g, dict):
        bad(grid_file, "top level", "expected a mapping")
    for k in g:
        if k not in KEYS:
            bad(grid_file, k, "unknown key (expected one of " + ", ".join(sorted(KEYS)) + ")")
    for k in ("dataset", "out", "users", "shards", "grid"):
        if k not in g:
            bad(grid_file, k, "missing")
    for k in ("users", "shards", "seed"):
        if k in g and (not isinstance(g[k], int) or isinstance(g[k], bool) or g[k] < (0 if k == "seed" else 1)):
            bad(grid_file, k, "expected a " + ("non-negative" if k == "seed" else "positive") + " integer")
    grid = g["grid"]
    if not isinstance(grid, dict):
        bad(grid_file, "grid", "expected a mapping of limits, methods, profiles")
    for k in grid:
        if k not in GRID_KEYS:
            bad(grid_file, "grid." + k, "unknown dimension (expected limits, methods, profiles)")
    return {
        "dataset": str(g["dataset"]),
        "out": str(g["out"]),
        "users": g["users"],
        "seed": g.get("seed", 0),
        "shards": g["shards"],
        "tasks": string_list(grid_file, "tasks", g.get("tasks"), False),
        "replay_args": string_list(grid_file, "replay_args", g.get("replay_args"), False),
        "sbatch_args": string_list(grid_file, "sbatch_args", g.get("sbatch_args"), False),
        "score_args": string_list(grid_file, "score_args", g.get("score_args"), False),
        "limits": string_list(grid_file, "grid.limits", grid.get("limits"), True),
        "methods": string_list(grid_file, "grid.methods", grid.get("methods"), True),
        "profiles": string_list(grid_file, "grid.profiles", grid.get("profiles"), False),
    }


def binary_has_user_profile():
    tasc = os.environ.get("TASC_BIN", "tasc")
    try:
        out = subprocess.run([tasc, "replay", "--help"], capture_output=True, text=True, check=False).stdout
    except OSError:
        return True  # not on this machine (a login node without the binary): leave it to the job
    return "--user-profile" in out


def submit(cmd, dry_run):
    print(" ".join(shlex.quote(c) for c in cmd), flush=True)
    if dry_run:
        return "DRYRUN"
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        print(f"sweep: sbatch failed: {r.stderr.strip()}", file=sys.stderr)
        sys.exit(1)
    job = r.stdout.strip().split(";")[0]
    print(f"  -> job {job}", flush=True)
    return job


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("grid")
    p.add_argument("--dry-run", action="store_true", help="print the sbatch commands, submit nothing")
    p.add_argument("--sbatch-arg", action="append", default=[], help="one more argument for every sbatch")
    a = p.parse_args()
    g = load_grid(a.grid)
    if g["profiles"] and not binary_has_user_profile():
        bad(a.grid, "grid.profiles", "this tasc has no `replay --user-profile` yet (issue 14); remove the dimension")
    sbatch = ["sbatch", "--parsable"] + g["sbatch_args"] + a.sbatch_arg
    study_sh, merge_sh = os.path.join(HERE, "study.sbatch"), os.path.join(HERE, "merge.sbatch")
    cells = 0
    for profile in g["profiles"] or [None]:
        for limits in g["limits"]:
            group = os.path.join(g["out"], *(["profile-" + profile] if profile else []), limits)
            arrays = []
            for method in g["methods"]:
                replay = ["--dataset", g["dataset"], "--users", str(g["users"]), "--seed", str(g["seed"]),
                          "--methods", method, "--limits", limits]
                if g["tasks"]:
                    replay += ["--tasks", ",".join(g["tasks"])]
                if profile:
                    replay += ["--user-profile", profile]
                name = "-".join(["tasc", *([profile] if profile else []), limits, method])
                arrays.append(submit(sbatch + [f"--array=0-{g['shards'] - 1}", f"--job-name={name}", study_sh,
                                               os.path.join(group, method)] + replay + g["replay_args"], a.dry_run))
                cells += 1
            submit(sbatch + ["--dependency=afterok:" + ":".join(arrays), "--job-name=tasc-merge-" + limits, merge_sh,
                             "study", group, str(g["shards"] * len(g["methods"]))] + g["score_args"], a.dry_run)
    print(f"sweep: {cells} cells x {g['shards']} array tasks, {g['users']} users per task and method "
          f"({'every task of the dataset' if not g['tasks'] else ', '.join(g['tasks'])})", file=sys.stderr)


if __name__ == "__main__":
    main()
