#!/usr/bin/python3
"""`make bench-compare`: mograd beside PyTorch on the three models, in one run (issue 8).

For each figure below and for 1 and 2 threads, runs `mograd bench <workload> --threads N
--json` and its PyTorch twin (bench/pytorch_models.py, one process serving every request, so
that `import torch` is paid once) with torch.set_num_threads(N), the two sides interleaved
(the side that goes first alternates) and repeated over rounds; each figure is the median
over rounds of each run's own median. PyTorch runs at its best as a careful user would: its
command alone has OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE removed, and each figure takes
PyTorch's best at or below mograd's thread count. The parameter counts of the two sides must
be equal (the twins are the same models).

Beside them, the machine's float32 GEMM peak (`mograd bench gemm`: Eigen as mograd calls it,
and PyTorch's OpenBLAS), and for each training step its achieved GFLOP/s (FLOPs counted from
the shapes, train/cli/bench_flops.h) as a share of the peak at that thread count.

Prints the table and appends it to bench/RESULTS.md as a dated section (--no-write: print
only). About 6-8 minutes on a quiet machine; --quick takes one round of fewer repeats.
    bench/compare_models.py [--mograd build/train/mograd] [--quick] [--rounds R] [--no-write]
"""
import argparse
import datetime
import itertools
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
THREADS = (1, 2)
GEMM_SIDE = 1024
# With several rounds, the first runs take 3 repeats, and each later run as many (up to the
# figure's) as fit in this many seconds at the pace of its last run: ~6-8 minutes in all on a
# quiet machine, and bounded (at 3 repeats) on a busy one.
RUN_BUDGET_S = 3.0


class Figure:
    """One row pair (1 and 2 threads) of the table: a workload at given sizes, what the issue
    requires of it, and the most timed repeats a run takes."""

    def __init__(self, label, name, repeats, sizes=None, ratio=None, latency=None, training=False):
        self.label, self.name, self.repeats, self.sizes = label, name, repeats, sizes or {}
        self.ratio = ratio or {}  # threads -> the least mograd / PyTorch throughput ratio
        self.latency = latency    # seconds: mograd's median must stay at or below it
        self.training = training  # a training step: its GFLOP/s is read against the peak


FIGURES = [
    Figure("cleaner step, 3×128, B32 T64", "cleaner", 15, {"batch": 32, "frames": 64, "layers": 3},
           ratio={1: 2.0, 2: 3.0}, training=True),
    Figure("cleaner step, 3×128, B32 T200", "cleaner", 5, {"batch": 32, "frames": 200, "layers": 3}, training=True),
    Figure("regressor step, B128 T64", "regressor", 15, {"batch": 128, "frames": 64}, ratio={1: 1.2, 2: 1.2},
           training=True),
    Figure("autoencoder step, B128 T64", "autoencoder", 15, {"batch": 128, "frames": 64}, ratio={1: 1.2, 2: 1.2},
           training=True),
    Figure("GAN iteration (D+GP, G), B32 T200", "inpaint", 5, {"batch": 32, "frames": 200, "layers": 2},
           ratio={1: 1.5, 2: 1.5}, training=True),
    Figure("LSTM 128→128 fwd+bwd, B32 T64", "lstm", 40, {"batch": 32, "frames": 64}, ratio={1: 1.5, 2: 1.5},
           training=True),
    # No target: issue 23 sets none for the GRU; the figure shows where it stands beside nn.GRU.
    Figure("GRU 128→128 fwd+bwd, B32 T64", "gru", 40, {"batch": 32, "frames": 64}, training=True),
    Figure("Conv1D 128→128 k3 fwd+bwd, B32 T64", "conv1d", 60, {"batch": 32, "frames": 64}, ratio={1: 1.0, 2: 1.0},
           training=True),
    Figure("cleaner streaming, 1 frame, B1", "stream", 5, {"layers": 3}, latency=16e-6),
    # PyTorch streams float32 weights: its twin of this row is the float32 one's.
    Figure("cleaner streaming, bf16 weights, B1", "stream", 5, {"layers": 3, "bf16": True}, latency=8e-6),
    Figure("regressor+autoencoder, 202 frames", "edit-infer", 100, {"frames": 202}, latency=3e-3),
    Figure("generator, 200 frames", "inpaint-infer", 60, {"frames": 200, "layers": 2}, latency=5e-3),
]
QUICK_REPEATS = 0.4  # --quick: this share of the repeats (at least 3), one round


def mograd_command(binary, name, threads, repeats, sizes):
    cmd = [binary, "bench", name, "--threads", str(threads), "--json", "--repeats", str(repeats)]
    for k, v in sizes.items():
        cmd += [f"--{k}"] if v is True else [f"--{k}", str(v)]
    return cmd


def mograd_run(binary, name, threads, repeats, sizes):
    out = subprocess.run(mograd_command(binary, name, threads, repeats, sizes), check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


# What holds PyTorch to AVX2 + FMA on a CPU that has more (AVX-512): ATen's kernels, oneDNN's
# (its convolutions and LSTMs) and OpenBLAS's each choose their code by the CPU at run time,
# and each takes a cap from its environment. A mograd build for x86-64-v3 is compared with a
# twin held to the same instruction set, as on a machine that has only AVX2.
AVX2_TWIN = {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2", "DNNL_MAX_CPU_ISA": "AVX2",
             "OPENBLAS_CORETYPE": "Haswell"}


def twin_caps(binary):
    """The environment caps for the twin of this mograd build ({} for a native build)."""
    return AVX2_TWIN if "x86-64-v3" in build_of(binary) else {}


class PyTorch:
    """bench/pytorch_models.py --serve: one request a line in, one JSON result a line out."""

    def __init__(self, caps=None):
        env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
        env.update(caps or {})
        self.proc = subprocess.Popen(["/usr/bin/python3", os.path.join(HERE, "pytorch_models.py"), "--serve"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=HERE)

    def run(self, name, threads, repeats, sizes):
        sizes = {k: v for k, v in sizes.items() if k != "bf16"}  # mograd's weight format alone
        self.proc.stdin.write(json.dumps({"name": name, "threads": threads, "repeats": repeats, **sizes}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            sys.exit(f"compare_models: pytorch_models.py stopped on {name} at {threads} threads")
        return json.loads(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def median_of(rows, key):
    return statistics.median(r[key] for r in rows)


def measure(binary, figures, rounds, repeat_share):
    """{(name, label, threads): {"mograd": [rows], "pytorch": [rows]}}, and the GEMM peaks."""
    torch = PyTorch(twin_caps(binary))
    runs = {}
    jobs = [(f, t) for f in figures for t in THREADS]
    jobs += [(Figure("GEMM", "gemm", 10, {"frames": GEMM_SIDE}), t) for t in THREADS]
    repeats = {}  # (label, threads, side) -> repeats of the next run
    for r in range(rounds):
        for i, (f, t) in enumerate(jobs):
            slot = runs.setdefault((f.name, f.label, t), {"mograd": [], "pytorch": []})
            sides = [("mograd", lambda n: mograd_run(binary, f.name, t, n, f.sizes)),
                     ("pytorch", lambda n: torch.run(f.name, t, n, f.sizes))]
            for side, run in (sides if (r + i) % 2 == 0 else sides[::-1]):
                key = (f.label, t, side)
                n = repeats.setdefault(key, max(3, round(f.repeats * repeat_share)) if rounds == 1 else 3)
                start = time.monotonic()
                slot[side].append(run(n))
                repeats[key] = min(f.repeats, max(3, int(n * RUN_BUDGET_S / (time.monotonic() - start))))
            print(f"  round {r + 1}/{rounds}: {f.label:<38} {t} thread{'s' if t > 1 else ' '}  "
                  f"mograd {slot['mograd'][-1]['frames_per_s']:>12,.0f}  pytorch {slot['pytorch'][-1]['frames_per_s']:>12,.0f} "
                  "frames/s", file=sys.stderr, flush=True)
    torch.close()
    return runs


def check_parity(runs):
    for (name, label, t), slot in runs.items():
        if name == "gemm":
            continue
        ours, theirs = slot["mograd"][0]["params"], slot["pytorch"][0]["params"]
        if ours != theirs:
            sys.exit(f"compare_models: {label}: mograd has {ours} parameters, the PyTorch twin {theirs}: not the same model")


def table(runs, figures):
    """The table's lines, and whether every target held."""
    # A peak is a ceiling, which other jobs on the cores can only lower: the best of the rounds.
    peak = {t: max(r["gflops_per_s"] for r in runs[("gemm", "GEMM", t)]["mograd"]) for t in THREADS}
    blas = {t: max(r["frames_per_s"] for r in runs[("gemm", "GEMM", t)]["pytorch"]) * 2.0 * GEMM_SIDE ** 2 * 1e-9
            for t in THREADS}
    best_gemm = {t: max(peak[t], blas[t]) for t in THREADS}  # the machine's best GEMM, whoever ran it
    version = next(iter(runs.values()))["pytorch"][0]["torch"]
    lines = [f"mograd beside PyTorch {version}: frames/s (medians); ratio = mograd / PyTorch's best at or below "
             "mograd's threads (its thread count in brackets)",
             f"{'workload':<38} {'thr':>3} {'mograd':>11} {'PyTorch':>15} {'ratio':>6} {'mograd time':>12} "
             f"{'target':>9} {'':>4} {'GFLOP/s':>8} {'% peak':>6}"]
    passed = True
    marks = []  # (label, threads, measured / target, what was measured): the figure's bars
    for f in figures:
        pytorch = {t: median_of(runs[(f.name, f.label, t)]["pytorch"], "frames_per_s") for t in THREADS}
        for t in THREADS:
            slot = runs[(f.name, f.label, t)]
            fps, seconds = median_of(slot["mograd"], "frames_per_s"), median_of(slot["mograd"], "median_s")
            best_t = max((u for u in THREADS if u <= t), key=lambda u: pytorch[u])
            ratio = fps / pytorch[best_t]
            target, verdict = "", ""
            took = f"{seconds * 1e6:.1f} µs" if seconds < 1e-3 else f"{seconds * 1e3:.2f} ms"
            if t in f.ratio:
                target, ok = f"≥ {f.ratio[t]:.1f}×", ratio >= f.ratio[t]
            elif f.latency:
                target, ok = f"≤ {f.latency * 1e3:.3g} ms" if f.latency >= 1e-4 else f"≤ {f.latency * 1e6:.3g} µs", \
                    seconds <= f.latency
            if target:
                verdict = "PASS" if ok else "MISS"
                passed &= ok
                score = ratio / f.ratio[t] if t in f.ratio else f.latency / seconds
                marks.append((f.label, t, score, f"{ratio:.2f}× (target {target})" if t in f.ratio
                              else f"{took} (target {target})"))
            gflops = slot["mograd"][0]["flops"] / seconds * 1e-9
            share = f"{100 * gflops / best_gemm[t]:5.0f}%" if f.training else ""
            lines.append(f"{f.label:<38} {t:>3} {fps:>11,.0f} {pytorch[best_t]:>11,.0f} [{best_t}] {ratio:>6.2f} "
                         f"{took:>12} {target:>9} {verdict:>4} {gflops:>8.1f} {share:>6}")
    for name, label in (("inpaint", "GAN iteration"), ("regressor", "regressor step")):
        f = next((f for f in figures if f.name == name), None)
        if f is None:  # not measured (--only)
            continue
        fps = {t: median_of(runs[(name, f.label, t)]["mograd"], "frames_per_s") for t in THREADS}
        scaling = fps[2] / fps[1]
        passed &= scaling >= 1.6
        lines.append(f"mograd 2 threads / 1 thread, {label}: {scaling:.2f}× (target ≥ 1.6×) "
                     f"{'PASS' if scaling >= 1.6 else 'MISS'}")
    lines.append(f"GEMM peak (best of the rounds), float32 {GEMM_SIDE}³: mograd (Eigen) {peak[1]:.0f} GFLOP/s at 1 thread, "
                 f"{peak[2]:.0f} at 2; PyTorch (its BLAS) {blas[1]:.0f} and {blas[2]:.0f}. "
                 "% peak: mograd's GFLOP/s over the better of the two at the same threads")
    for t in THREADS:
        pools = {json.dumps(r.get("pools", {}), sort_keys=True) for k, slot in runs.items() if k[2] == t
                 for r in slot["pytorch"]}
        lines.append(f"PyTorch's thread pools at {t} thread{'s' if t > 1 else ''}: {', '.join(sorted(pools))}")
    return lines, passed, marks


def ratio_svg(marks, title, line_label="target"):
    """A standalone SVG: one bar per workload and thread count, its length the measured value
    over its target (a throughput ratio over the ratio asked for, or the latency asked for over
    the one measured), so that every target sits on one line at 1 and a bar past it passed.
    A sweep draws mograd / PyTorch itself, the line at 1 being parity."""
    row, left, width = 22, 330, 420
    top = 40
    height = top + row * len(marks) + 40
    top_value = max([1.5] + [m[2] for m in marks])
    x = lambda v: left + width * min(v, top_value) / top_value
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{left + width + 240}" height="{height}" '
           'font-family="sans-serif" font-size="12">',
           f'<text x="10" y="20" font-size="14">{escape(title)}</text>']
    for i, (label, threads, score, text) in enumerate(marks):
        y = top + i * row
        colour = "#2a7f3f" if score >= 1 else "#c0392b"
        out.append(f'<text x="{left - 8}" y="{y + 14}" text-anchor="end">{escape(label)}, {threads} thr</text>')
        out.append(f'<rect x="{left}" y="{y + 3}" width="{x(score) - left:.1f}" height="{row - 8}" fill="{colour}"/>')
        out.append(f'<text x="{x(score) + 6:.1f}" y="{y + 14}">{escape(text)}</text>')
    out.append(f'<line x1="{x(1):.1f}" y1="{top - 6}" x2="{x(1):.1f}" y2="{top + row * len(marks)}" stroke="black" '
               'stroke-dasharray="4 3"/>')
    out.append(f'<text x="{x(1):.1f}" y="{top + row * len(marks) + 16}" text-anchor="middle">{escape(line_label)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def escape(text):
    return str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def build_of(binary):
    """What `mograd info --cpu` says the binary was built for: "-march=x86-64-v3"."""
    for line in sh(binary, "info", "--cpu").splitlines():
        if line.startswith("build"):
            return line.split(None, 1)[1]
    return "?"


def sh(*cmd):
    return subprocess.run(cmd, capture_output=True, text=True).stdout.strip()


def machine():
    lscpu = dict(line.split(":", 1) for line in sh("lscpu").splitlines() if ":" in line)
    # A virtual CPU's model name can be as bare as "AMD EPYC": the family and model tell its
    # generation (AMD family 25 is Zen 3/4, 26 Zen 5), the flags what its kernels may use.
    get = lambda key: lscpu.get(key, "?").strip()
    flags = get("Flags").split()
    isa = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "no AVX2"
    return (f"`{get('Model name')}` (lscpu model name; {get('Vendor ID')} family {get('CPU family')} model "
            f"{get('Model')}, {isa}), {get('CPU(s)')} cores")


def load():
    return sh("uptime").split("load average:")[-1].strip()


def sweep(binary, layer, axes, rounds):
    """`mograd bench LAYER` over every combination of `axes` ({"hidden": [64, 128], "batch":
    [1, 32]}) beside its PyTorch twin at the same sizes, at 1 and 2 threads, interleaved; and
    the GEMM peak of each side. Returns the table's lines, and a bar per size and thread count
    (mograd / PyTorch) for ratio_svg."""
    names = list(axes)
    combos = [dict(zip(names, values)) for values in itertools.product(*(axes[n] for n in names))]
    torch = PyTorch(twin_caps(binary))
    rows, peaks = {}, {}
    for _ in range(rounds):
        for t in THREADS:
            peaks.setdefault(("mograd", t), []).append(mograd_run(binary, "gemm", t, 5, {})["gflops_per_s"])
            g = torch.run("gemm", t, 5, {})
            peaks.setdefault(("pytorch", t), []).append(g["frames_per_s"] * 2.0 * GEMM_SIDE ** 2 * 1e-9)
            for c in combos:
                key = (tuple(c.values()), t)
                rows.setdefault(key, {"mograd": [], "pytorch": []})
                rows[key]["mograd"].append(mograd_run(binary, layer, t, 10, c))
                rows[key]["pytorch"].append(torch.run(layer, t, 10, c))
    torch.close()
    lines = [f"mograd bench {layer} beside its PyTorch twin (frames/s, medians of {rounds} round{'s' if rounds > 1 else ''}; "
             "ratio > 1: mograd is faster)",
             "".join(f"{n:>9}" for n in names) + f" {'thr':>3} {'mograd':>11} {'PyTorch':>11} {'ratio':>6} {'GFLOP/s':>8} "
             f"{'% peak':>6}"]
    marks = []
    for t in THREADS:
        best = max(max(peaks[("mograd", t)]), max(peaks[("pytorch", t)]))
        for c in combos:
            slot = rows[(tuple(c.values()), t)]
            ours, theirs = median_of(slot["mograd"], "frames_per_s"), median_of(slot["pytorch"], "frames_per_s")
            gflops = median_of(slot["mograd"], "gflops_per_s")
            lines.append("".join(f"{v:>9}" for v in c.values()) + f" {t:>3} {ours:>11,.0f} {theirs:>11,.0f} "
                         f"{ours / theirs:>6.2f} {gflops:>8.1f} {100 * gflops / best:>5.0f}%")
            marks.append((", ".join(f"{n} {v}" for n, v in c.items()) or layer, t, ours / theirs, f"{ours / theirs:.2f}×"))
        lines.append(f"GEMM peak at {t} thread{'s' if t > 1 else ''} (1024³, best of the rounds): mograd "
                     f"{max(peaks[('mograd', t)]):.0f} GFLOP/s, PyTorch {max(peaks[('pytorch', t)]):.0f}; "
                     "% peak is against the better")
    return lines, marks


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mograd", default="build/train/mograd", help="the mograd program (default build/train/mograd)")
    p.add_argument("--quick", action="store_true", help="one round, fewer repeats (~3 minutes)")
    p.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    p.add_argument("--no-write", action="store_true", help="print the table only, leave bench/RESULTS.md alone")
    p.add_argument("--command", default=None, help="the command to record in RESULTS.md (default: this one)")
    p.add_argument("--only", default=None,
                   help="comma-separated workloads (cleaner, regressor, ..., stream; `mograd bench` names) to measure "
                        "alone; the GEMM peak is always measured")
    p.add_argument("--sweep", choices=("lstm", "gru", "conv1d"), help="a layer's size sweep beside its twin instead "
                   "of the workload table: --hidden (lstm, gru), --channels and --kernel (conv1d), --batch, --frames")
    sizes = ("hidden", "layers", "channels", "kernel", "batch", "frames")
    for size in sizes:
        p.add_argument(f"--{size}", help=f"--sweep: comma-separated {size} values")
    args = p.parse_args()
    if args.sweep:
        axes = {n: [int(v) for v in getattr(args, n).split(",")] for n in sizes if getattr(args, n)}
        started, load_before = datetime.datetime.now(datetime.timezone.utc), load()
        lines, marks = sweep(args.mograd, args.sweep, axes, 1 if args.quick else args.rounds)
        print("\n".join(lines))
        if not args.no_write:
            command = args.command or " ".join(["bench/compare_models.py", *sys.argv[1:]])
            svg_name = f"sweep-{args.sweep}-{started:%Y%m%d-%H%M}.svg"
            with open(os.path.join(HERE, svg_name), "w") as out:
                out.write(ratio_svg(marks, f"mograd bench {args.sweep} / its PyTorch twin (frames/s), "
                                           f"{build_of(args.mograd)}, {started:%Y-%m-%d %H:%M} UTC", "PyTorch's speed"))
            with open(os.path.join(HERE, "RESULTS.md"), "a") as out:
                out.write("\n".join([f"\n## {started:%Y-%m-%d %H:%M} UTC — `{command}`\n",
                                      f"Machine: {machine()}, mograd built with {build_of(args.mograd)}. Load average before: "
                                      f"{load_before}; after: {load()}.\n", "```", *lines, "```",
                                      f"\n![mograd / PyTorch per size and thread count]({svg_name})"]) + "\n")
        return
    figures = FIGURES
    if args.only:
        wanted = set(args.only.split(","))
        unknown = wanted - {f.name for f in FIGURES}
        if unknown:
            sys.exit(f"compare_models: --only: unknown workload(s) {', '.join(sorted(unknown))}; "
                     f"expected some of {', '.join(sorted({f.name for f in FIGURES}))}")
        figures = [f for f in FIGURES if f.name in wanted]
    rounds, share = (1, QUICK_REPEATS) if args.quick else (args.rounds, 1.0)

    started, load_before = datetime.datetime.now(datetime.timezone.utc), load()
    runs = measure(args.mograd, figures, rounds, share)
    check_parity(runs)
    lines, passed, marks = table(runs, figures)
    load_after = load()
    print("\n".join(lines))
    print(f"\nload average (1, 5, 15 min) before: {load_before}; after: {load_after}")
    if args.no_write:
        return
    command = args.command or " ".join(["bench/compare_models.py", *sys.argv[1:]])
    commit = sh("git", "-C", HERE, "log", "-1", "--format=%h %s")
    minutes = (datetime.datetime.now(datetime.timezone.utc) - started).total_seconds() / 60
    commit = commit if len(commit) <= 80 else commit[:79] + "…"
    section = [f"\n## {started:%Y-%m-%d %H:%M} UTC — `{command}` (commit {commit})\n",
               f"Machine: {machine()}. {rounds} interleaved round{'s' if rounds > 1 else ''}, {minutes:.1f} minutes. "
               f"Load average (1, 5, 15 min) before: {load_before}; after: {load_after} "
               "(a load above ~0.3 means other jobs shared the 2 cores: the 2-thread figures suffer most). "
               f"mograd built with {build_of(args.mograd)}"
               + (f"; the PyTorch twin held to AVX2 with {' '.join(f'{k}={v}' for k, v in twin_caps(args.mograd).items())}"
                  if twin_caps(args.mograd) else "") + ".\n",
               "```", *lines, "```"]
    svg_name = f"ratios-{started:%Y%m%d-%H%M}.svg"
    with open(os.path.join(HERE, svg_name), "w") as out:
        out.write(ratio_svg(marks, f"mograd / PyTorch against the targets, {build_of(args.mograd)}, {started:%Y-%m-%d %H:%M} UTC"))
    section.append(f"\n![each target's measured value over the target]({svg_name})\n")
    with open(os.path.join(HERE, "RESULTS.md"), "a") as out:
        out.write("\n".join(section) + "\n")
    print(f"\nappended to {os.path.join(HERE, 'RESULTS.md')}; every target held: {passed}")


if __name__ == "__main__":
    main()
