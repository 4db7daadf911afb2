#pragma once
// What every benchmark file shares: registration under the naming scheme main.cpp pairs
// on, throughput counters, and the once-per-configuration validation against the reference.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <initializer_list>
#include <set>
#include <span>
#include <string>

#include "tensor/parallel.h"
#include "tensor/tensor.h"

namespace bench {

// Each kernel family registers its benchmarks; main calls these in a fixed order so the
// table always reads in the same order.
void register_gemm();
void register_elementwise();
void register_conv1d();
void register_graph();
void register_lstm();
void register_stream();
void register_packed_gemv();
void register_blas();

// One implementation of a benchmark case: its variant name and the benchmark function.
struct Variant {
  std::string name;
  std::function<void(benchmark::State&)> fn;
};

// Registers "<family>/<variant>/<case>/threads:<n>" (see main.cpp) for the reference and
// the variant measured against it, at each thread count. Twins are registered back to back
// so that they run one after the other: a machine that drifts (turbo, a neighbour's load)
// then shifts both sides of a ratio alike.
// Real time, not CPU time: the CPU clock only sees the benchmark's own thread, not the
// OpenMP workers, so it would flatter every multi-threaded run.
inline void add_twins(const std::string& family, const std::string& case_name, const Variant& reference,
                      const Variant& measured, std::initializer_list<int> threads = {1, 2}) {
  for (int t : threads)
    for (const Variant* v : {&reference, &measured})
      benchmark::RegisterBenchmark((family + "/" + v->name + "/" + case_name).c_str(), v->fn)
          ->ArgName("threads")
          ->Arg(t)
          ->UseRealTime()
          ->Unit(benchmark::kMicrosecond);
}

// The thread count of this run (its "threads" arg), applied to mograd and Eigen alike.
inline int use_threads(const benchmark::State& state) {
  int n = static_cast<int>(state.range(0));
  mograd::set_num_threads(n);
  return n;
}

// `amount` units of work per iteration, reported per second of real time.
inline benchmark::Counter rate(double amount) {
  return benchmark::Counter(amount, benchmark::Counter::kIsIterationInvariantRate);
}

// Runs `check` the first time `key` is seen (by any variant: twins share their key).
// Google Benchmark calls a benchmark function several times while it sizes the iteration
// count and once per repetition; validating once is enough.
inline bool first_time(const std::string& key) {
  static std::set<std::string> seen;
  return seen.insert(key).second;
}
template <class Check> void validate_once(const std::string& key, Check check) {
  if (first_time(key)) check();
}

// A float32 tensor's elements, for expect_close.
inline std::span<const float> values(const mograd::Tensor& t) {
  return {t.data<float>(), static_cast<std::size_t>(t.numel())};
}

// Exits with a clear message unless max|got − want| ≤ rtol · max|want| (a relative error
// on the scale of the result, which is what float32 rounding grows with).
inline void expect_close(const std::string& key, const char* what, std::span<const float> got,
                         std::span<const float> want, double rtol) {
  if (got.size() != want.size()) {
    std::fprintf(stderr, "mograd_bench: validation of %s failed: %s has %zu elements, the reference %zu\n", key.c_str(),
                 what, got.size(), want.size());
    std::exit(EXIT_FAILURE);
  }
  double worst = 0.0, scale = 0.0;
  std::size_t at = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    double d = std::abs(double(got[i]) - double(want[i]));
    if (!(d <= worst)) worst = d, at = i;  // NaN counts as the worst
    scale = std::max(scale, std::abs(double(want[i])));
  }
  if (worst <= rtol * std::max(scale, 1e-30)) return;
  std::fprintf(stderr,
               "mograd_bench: validation of %s failed: %s differs from the reference by %.3g at element %zu "
               "(got %.7g, want %.7g), more than %.1g of the reference's largest magnitude %.3g\n",
               key.c_str(), what, worst, at, double(got[at]), double(want[at]), rtol, scale);
  std::exit(EXIT_FAILURE);
}

}  // namespace bench
