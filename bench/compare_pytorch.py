#!/usr/bin/python3
"""`make bench`: mograd's benchmarks, then the layers beside PyTorch in the same run.

Runs build/bench/mograd_bench (its table and Ratios section go straight to the terminal)
with a JSON copy of the results, then bench/pytorch_layers.py, and prints, for each layer
and thread count, mograd's and PyTorch's frames per second and their ratio (> 1: mograd is
faster), also against PyTorch's best over 1 and 2 threads.

PyTorch is measured at its best: OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE (set on some of
these machines to protect old OpenBLAS builds) are removed from its command alone.
"""
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
LAYERS = ("lstm", "conv1d")


def run_mograd(binary, extra_args):
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        subprocess.run([binary, f"--benchmark_out={out.name}", "--benchmark_out_format=json", *extra_args], check=True)
        with open(out.name) as f:
            return json.load(f)["benchmarks"]


def mograd_frames(results):
    """{(layer, threads): frames/s} from the medians of the `<layer>/mograd/...` runs."""
    found = {}
    for r in results:
        m = re.match(r"(\w+)/mograd/[^/]+/threads:(\d+)", r["name"])
        if m and m.group(1) in LAYERS and r.get("aggregate_name") == "median" and "frames" in r:
            found[(m.group(1), int(m.group(2)))] = r["frames"]
    return found


def pytorch_frames():
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    out = subprocess.run(["/usr/bin/python3", os.path.join(HERE, "pytorch_layers.py"), *LAYERS], env=env, check=True,
                         capture_output=True, text=True).stdout
    rows = [json.loads(line) for line in out.splitlines() if line.strip()]
    return {(r["layer"], r["threads"]): r["frames_per_s"] for r in rows}, (rows[0]["torch"] if rows else "?")


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "build/bench/mograd_bench"
    ours = mograd_frames(run_mograd(binary, sys.argv[2:]))
    theirs, version = pytorch_frames()
    print(f"\nLayers beside PyTorch {version} (frames/s, medians; ratio > 1: mograd is faster)")
    print(f"{'layer':<8} {'threads':>7} {'mograd':>12} {'pytorch':>12} {'ratio':>6}  {'pytorch best':>12} {'ratio':>6}")
    for layer in LAYERS:
        best = max((v for (l, _), v in theirs.items() if l == layer), default=None)
        for threads in (1, 2):
            m, t = ours.get((layer, threads)), theirs.get((layer, threads))
            if m is None or t is None:
                print(f"{layer:<8} {threads:>7}   (missing: {'mograd' if m is None else 'pytorch'})")
                continue
            print(f"{layer:<8} {threads:>7} {m:>12,.0f} {t:>12,.0f} {m / t:>6.2f}  {best:>12,.0f} {m / best:>6.2f}")


if __name__ == "__main__":
    main()
