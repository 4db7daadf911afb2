#pragma once
// `mograd bench`: one workload of bench_workloads.h (a model's training step, a layer's
// forward + backward, an inference, a GEMM) with the thesis's shapes, timed after a warm-up
// as the median of repeats. What users benchmark with; `make bench-compare` runs it beside
// the PyTorch twins of bench/pytorch_models.py.
//
// Sizes take lists (`--hidden 64,128,256 --batch 1,32`): every combination is timed, one
// table row each, and a sweep (or --peak, or --svg) also times the machine's GEMM peak
// (the gemm workload at 1024, same threads) first, so each row reads as a share of it;
// --svg draws GFLOP/s against the size swept most beside that peak.
//   --json: one object per combination {name, threads, batch, frames, median_s,
//   frames_per_s, params, flops, gflops_per_s} (+ hidden or channels and kernel for the
//   layers, peak_gflops_per_s when the peak was timed, layers for the recurrent models,
//   weights for stream); for stream, median_s and flops are per frame. flops counts the
//   GEMM-like products from the shapes (bench_flops.h).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace mograd {

struct BenchArgs {
  std::string what;
  // Each list empty: the workload's default.
  std::vector<std::int64_t> batch, frames, layers, hidden, channels, kernel;
  int threads = 0;  // 0: the program's (--threads before `bench`)
  int repeats = 20, warmup = 3;
  bool json = false;
  bool bf16 = false;  // stream: bf16 weights
  std::string cell = "lstm";  // the recurrent models' cells
  bool peak = false;  // time the GEMM peak even for one combination
  std::string svg;    // GFLOP/s against size, beside the peak
};

void add_bench_command(CLI::App& app, BenchArgs& args);
int run_bench(const BenchArgs& args);

}  // namespace mograd
