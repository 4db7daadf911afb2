#pragma once
// `mograd bench`: one workload of bench_workloads.h (a model's training step, a layer's
// forward + backward, an inference, a GEMM) with the thesis's shapes, timed after a warm-up
// as the median of repeats. What users benchmark with; `make bench-compare` runs it beside
// the PyTorch twins of bench/pytorch_models.py.
//   --json: one object {name, threads, batch, frames, median_s, frames_per_s, params, flops,
//   gflops_per_s} (+ layers for the recurrent models); for stream, median_s and flops are
//   per frame. flops counts the GEMM-like products from the shapes (bench_flops.h).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace mograd {

struct BenchArgs {
  std::string what;
  std::int64_t batch = 0, frames = 0, layers = 0;  // 0: the workload's default
  int threads = 0;                                 // 0: the program's (--threads before `bench`)
  int repeats = 20, warmup = 3;
  bool json = false;
  bool bf16 = false;  // stream: bf16 weights
};

void add_bench_command(CLI::App& app, BenchArgs& args);
int run_bench(const BenchArgs& args);

}  // namespace mograd
