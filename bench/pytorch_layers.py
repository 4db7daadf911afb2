#!/usr/bin/python3
"""PyTorch's side of the layer benchmarks, with the shapes of bench/bench_lstm.cpp and
bench/bench_conv1d.cpp: one forward + backward (input and weight gradients) per iteration,
float32, after a warm-up, median of repeats. Prints one JSON object per line:
    {"layer": "lstm", "threads": 1, "frames_per_s": ..., "median_s": ..., "torch": "1.13.1"}

Run by bench/compare_pytorch.py (which `make bench` calls), or alone:
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 bench/pytorch_layers.py
"""
import ctypes
import json
import statistics
import sys
import time

import torch


def _loaded_blas():
    """The BLAS library this process mapped for PyTorch (Debian's torch calls libblas.so.3,
    an alternative that may be OpenBLAS (pthread, OpenMP or serial build) or BLIS), and
    ctypes handles to it."""
    with open("/proc/self/maps") as f:
        paths = sorted({line.split()[-1] for line in f if "/lib" in line and ("blas" in line or "blis" in line)})
    return [(p, ctypes.CDLL(p)) for p in paths if p.endswith((".so", ".so.0", ".so.3", ".so.4")) or ".so." in p]


def hold_threads(n):
    """Holds every thread pool PyTorch's kernels may use to n threads: ATen's intra-op pool
    and OpenMP (torch.set_num_threads), and the BLAS library's own pool
    (OpenBLAS's pthread build ignores OpenMP's count). Returns what each pool reports
    afterwards, so the caller can check and print it: {"aten": n, "blas": "openblas-pthread 1"}."""
    torch.set_num_threads(n)
    report = {"aten": torch.get_num_threads()}
    for path, lib in _loaded_blas():
        name = path.rsplit("/", 2)[-2] if "/openblas-" in path or "/blis-" in path else path.rsplit("/", 1)[-1]
        if hasattr(lib, "openblas_set_num_threads"):
            lib.openblas_set_num_threads(n)
            report["blas"] = f"{name} {lib.openblas_get_num_threads()}"
        elif hasattr(lib, "bli_thread_set_num_threads"):
            lib.bli_thread_set_num_threads(ctypes.c_long(n))
            report["blas"] = f"{name} {lib.bli_thread_get_num_threads()}"
    return report


def held_to(n):
    """hold_threads(n), refusing to measure when a pool did not take the count."""
    report = hold_threads(n)
    counts = [report["aten"]] + ([int(report["blas"].rsplit(" ", 1)[1])] if "blas" in report else [])
    if any(c != n for c in counts):
        sys.exit(f"pytorch twin: asked for {n} threads, the pools report {report}")
    return report


def median_seconds(step, repeats=15, min_time=0.05):
    for _ in range(3):  # warm-up: allocator, oneDNN primitive caches
        step()
    times = []
    for _ in range(repeats):
        n, start = 0, time.perf_counter()
        while True:
            step()
            n += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time:
                break
        times.append(elapsed / n)
    return statistics.median(times)


def recurrent_step_fn(module, B=32, T=64, H=128, L=1):
    """module (torch.nn.LSTM, torch.nn.GRU), L layers H -> H over [B, T, H]; returns the step,
    the frames it processes and the layer."""
    rnn = module(H, H, num_layers=L, batch_first=True)
    x = torch.randn(B, T, H, requires_grad=True)
    g = torch.randn(B, T, H)

    def step():
        rnn.zero_grad(set_to_none=True)
        x.grad = None
        y, _ = rnn(x)
        y.backward(g)

    return step, B * T, rnn


def lstm_step_fn(B=32, T=64, H=128, L=1):
    return recurrent_step_fn(torch.nn.LSTM, B, T, H, L)


def gru_step_fn(B=32, T=64, H=128, L=1):
    return recurrent_step_fn(torch.nn.GRU, B, T, H, L)


def conv1d_step_fn(B=32, T=200, C=64, K=3):
    """Conv1d C -> C, kernel K, over [B, C, T]; returns the step, its frames and the layer."""
    conv = torch.nn.Conv1d(C, C, K, padding=K // 2)
    x = torch.randn(B, C, T, requires_grad=True)
    g = torch.randn(B, C, T)

    def step():
        conv.zero_grad(set_to_none=True)
        x.grad = None
        conv(x).backward(g)

    return step, B * T, conv


def main():
    layers = {"lstm": lstm_step_fn, "gru": gru_step_fn, "conv1d": conv1d_step_fn}
    wanted = sys.argv[1:] or list(layers)
    torch.manual_seed(0)
    for threads in (1, 2):
        pools = held_to(threads)
        for name in wanted:
            step, frames, _ = layers[name]()
            s = median_seconds(step)
            print(json.dumps({"layer": name, "threads": threads, "median_s": s, "frames_per_s": frames / s,
                              "torch": str(torch.__version__), "pools": pools}), flush=True)


if __name__ == "__main__":
    main()
