#!/usr/bin/env python3
"""The first grounding in a process, as a one-frame `tasc build-graph` pays it (docs/perception.md,
"The first grounding in a process").

Google Benchmark times a warm loop: its median is what a process grounding many frames sees from
the second frame on. The first call also faults its buffers in and fills its caches. This runs
bench_perception once per fresh process with a single iteration of each benchmark named, --runs
times, and prints each one's median and range of CPU time (and of wall time), with the heap policy
the binary ran under (its context lines). Run on one core, like the warm figures:

  taskset -c 1 /usr/bin/python3 bench/first_grounding.py build/bench/bench_perception \\
      'RealCapture/table_a$' 'RealCapture/table_e$' --runs 5

Pass a second binary with --against to alternate the two run by run (an A/B on a loaded machine).
"""
import argparse
import json
import statistics
import subprocess
import sys

# A minimum time this short makes Google Benchmark 1.7 stop after one iteration.
ONE_ITERATION_MIN_TIME_S = "0.000001"


def one_run(binary, benchmark_filter):
    """Runs one fresh process: {benchmark name: (cpu ms, wall ms)}, and its context."""
    out = subprocess.run(
        [binary, "--benchmark_filter=" + benchmark_filter,
         "--benchmark_min_time=" + ONE_ITERATION_MIN_TIME_S, "--benchmark_format=json"],
        check=True, capture_output=True, text=True).stdout
    report = json.loads(out)
    times = {}
    for b in report["benchmarks"]:
        if b.get("iterations") != 1:
            sys.exit(f"{binary}: {b['name']} ran {b.get('iterations')} iterations, not one")
        scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
        times[b["name"]] = (b["cpu_time"] * scale, b["real_time"] * scale)
    context = {k: report["context"].get(k, "?") for k in ("heap_policy", "heap_huge_pages")}
    return times, context


def summary(values):
    return f"{statistics.median(values):7.1f} ms ({min(values):.1f}-{max(values):.1f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binary")
    ap.add_argument("filters", nargs="+", help="benchmark name patterns, one process each")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--against", help="a second bench_perception, run alternately")
    args = ap.parse_args()
    binaries = [args.binary] + ([args.against] if args.against else [])
    cpu = {b: {} for b in binaries}
    wall = {b: {} for b in binaries}
    contexts = {}
    for _ in range(args.runs):
        for f in args.filters:
            for b in binaries:
                times, contexts[b] = one_run(b, f)
                for name, (c, w) in times.items():
                    cpu[b].setdefault(name, []).append(c)
                    wall[b].setdefault(name, []).append(w)
    for b in binaries:
        ctx = ", ".join(f"{k} {v}" for k, v in contexts[b].items())
        print(f"{b} ({ctx}), first grounding in a process, {args.runs} processes:")
        for name in cpu[b]:
            print(f"  {name:40s} cpu {summary(cpu[b][name])}  wall {summary(wall[b][name])}")


if __name__ == "__main__":
    main()
