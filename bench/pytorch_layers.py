#!/usr/bin/python3
"""PyTorch's side of the layer benchmarks, with the shapes of bench/bench_lstm.cpp and
bench/bench_conv1d.cpp: one forward + backward (input and weight gradients) per iteration,
float32, after a warm-up, median of repeats. Prints one JSON object per line:
    {"layer": "lstm", "threads": 1, "frames_per_s": ..., "median_s": ..., "torch": "1.13.1"}

Run by bench/compare_pytorch.py (which `make bench` calls), or alone:
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 bench/pytorch_layers.py
"""
import json
import statistics
import sys
import time

import torch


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


def lstm_step_fn(B=32, T=64, H=128):
    """LSTM H -> H over [B, T, H]; returns the step, the frames it processes and the layer."""
    lstm = torch.nn.LSTM(H, H, batch_first=True)
    x = torch.randn(B, T, H, requires_grad=True)
    g = torch.randn(B, T, H)

    def step():
        lstm.zero_grad(set_to_none=True)
        x.grad = None
        y, _ = lstm(x)
        y.backward(g)

    return step, B * T, lstm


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
    layers = {"lstm": lstm_step_fn, "conv1d": conv1d_step_fn}
    wanted = sys.argv[1:] or list(layers)
    torch.manual_seed(0)
    for threads in (1, 2):
        torch.set_num_threads(threads)
        for name in wanted:
            step, frames, _ = layers[name]()
            s = median_seconds(step)
            print(json.dumps({"layer": name, "threads": threads, "median_s": s, "frames_per_s": frames / s,
                              "torch": str(torch.__version__)}), flush=True)


if __name__ == "__main__":
    main()
