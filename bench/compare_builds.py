#!/usr/bin/env python3
"""Two builds of mograd timed in turns on the same machine: their Google Benchmark programs,
or their `mograd bench` workloads (a model's training step, at the sizes of bench-compare).

    bench/compare_builds.py --before OLD/bench/mograd_bench --after build/bench/mograd_bench \
        --filter '^(gemm|lstm|conv1d|stream)/' [--rounds 3]
    bench/compare_builds.py --before OLD/train/mograd --after build/train/mograd \
        --workloads inpaint,regressor,autoencoder [--threads 1,2] [--rounds 3]

Each round runs every benchmark (or workload) in both programs, before then after, so a
change of load or clock during the run falls on both. Printed: per benchmark, the median real
time of each build over the rounds and after / before (below 1: the after build is faster);
for a workload whose flops differ between the builds (the model changed), also the time per
flop after / before.
Only benchmarks both programs have are compared; a name one of them lacks is listed apart.
docs/benchmarking.md says when to use it (a change that must not slow a path down).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

import compare_models


def run(binary, pattern):
    """{name: real time in ns} of one run of the program over the benchmarks `pattern` selects."""
    out = subprocess.run([binary, f"--benchmark_filter={pattern}", "--benchmark_format=json"], check=True,
                         capture_output=True, text=True).stdout
    unit = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
    rows = json.loads(out)["benchmarks"]
    # mograd_bench repeats each benchmark and reports only the aggregates (bench/main.cpp):
    # the median is the one to compare; a program that reports each iteration gives those.
    medians = {b["run_name"]: b["real_time"] * unit[b["time_unit"]] for b in rows
               if b.get("run_type") == "aggregate" and b.get("aggregate_name") == "median"}
    return medians or {b["name"]: b["real_time"] * unit[b["time_unit"]] for b in rows
                       if b.get("run_type", "iteration") == "iteration"}


def workloads():
    """{label: (name, sizes, repeats)}: the workloads of compare_models.py (bench-compare), each
    at its sizes and repeats; a label is the name, with "-bf16" for the bf16 weights' row."""
    out = {}
    for f in compare_models.FIGURES:
        if f.name == "gemm":
            continue
        label = f.name + ("-bf16" if f.sizes.get("bf16") else "")
        out.setdefault(label, (f.name, f.sizes, f.repeats))
    return out


def run_workload(binary, workload, threads):
    """(median ns, flops) of one `mograd bench NAME` run."""
    name, sizes, repeats = workload
    out = subprocess.run(compare_models.mograd_command(binary, name, threads, repeats, sizes), check=True,
                         capture_output=True, text=True).stdout
    row = json.loads(out.strip().splitlines()[-1])
    return row["median_s"] * 1e9, row.get("flops")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", required=True, help="the reference build's mograd_bench (or mograd)")
    parser.add_argument("--after", required=True, help="the build under test's mograd_bench (or mograd)")
    parser.add_argument("--filter", default=".", help="a --benchmark_filter regular expression")
    known = workloads()
    parser.add_argument("--workloads", help=f"`mograd bench` workloads instead: some of {','.join(known)}")
    parser.add_argument("--threads", default="1,2", help="with --workloads: thread counts")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error(f"--rounds: expected an integer >= 1, got {args.rounds}")
    chosen = args.workloads.split(",") if args.workloads else []
    unknown = [w for w in chosen if w not in known]
    if unknown:
        parser.error(f"--workloads: unknown {', '.join(unknown)}; expected some of {','.join(known)}")
    for side in ("before", "after"):
        if not os.access(getattr(args, side), os.X_OK):
            parser.error(f"--{side}: {getattr(args, side)} is not an executable program")
    threads = [int(t) for t in args.threads.split(",")]
    times = {"before": {}, "after": {}}
    flops = {"before": {}, "after": {}}  # a workload's work per step, as each build counts it
    for r in range(args.rounds):
        for side in ("before", "after"):
            binary = getattr(args, side)
            if chosen:
                got = {}
                for w in chosen:
                    for t in threads:
                        got[f"{w}/threads:{t}"], flops[side][f"{w}/threads:{t}"] = run_workload(binary, known[w], t)
            else:
                got = run(binary, args.filter)
            for name, ns in got.items():
                times[side].setdefault(name, []).append(ns)
        print(f"round {r + 1} of {args.rounds} done", file=sys.stderr)
    both = [n for n in times["after"] if n in times["before"]]
    if not both:
        sys.exit("compare_builds: the two programs share no benchmark under this filter")
    width = max(len(n) for n in both)
    print(f"{'benchmark':<{width}}  {'before':>12}  {'after':>12}  after/before  per flop")
    for name in both:
        b, a = statistics.median(times["before"][name]), statistics.median(times["after"][name])
        # A model that changed between the builds (a layer more) does other work: its time
        # per flop is then the figure to compare.
        fb, fa = flops["before"].get(name), flops["after"].get(name)
        per_flop = f"{(a / fa) / (b / fb):>9.3f} (work ×{fa / fb:.3f})" if fb and fa and fb != fa else ""
        print(f"{name:<{width}}  {b / 1e3:>10.1f}µs  {a / 1e3:>10.1f}µs  {a / b:>12.3f}  {per_flop}")
    for side in ("before", "after"):
        other = "after" if side == "before" else "before"
        alone = sorted(n for n in times[side] if n not in times[other])
        if alone:
            print(f"only in {side}: {', '.join(alone)}")


if __name__ == "__main__":
    main()
