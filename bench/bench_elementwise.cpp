// Elementwise kernels on 16M float32 elements (64 MB per array, far beyond the caches, so
// memory-bound): mograd::add / mograd::sigmoid against Eigen array expressions written
// into a preallocated output. The ratio shows mograd's dispatch, its parallel_for split and
// the pooled output allocation.
//
// Eigen does not thread coefficient-wise expressions, so the reference cuts the array
// into one contiguous piece per thread with OpenMP itself; otherwise its 2-thread runs
// would be 1-thread runs and the ratio would flatter mograd.
#include <omp.h>

#include <Eigen/Core>
#include <fmt/format.h>

#include "bench/bench.h"
#include "tensor/ops_elementwise.h"
#include "tensor/random.h"

namespace bench {
namespace {

constexpr std::int64_t kElements = std::int64_t{1} << 24;

using Array = Eigen::Map<Eigen::ArrayXf>;
using ConstArray = Eigen::Map<const Eigen::ArrayXf>;

struct Op {
  const char* name;
  int arrays;  // arrays streamed per element: inputs read plus the output written
  mograd::Tensor (*mograd)(const mograd::Tensor& a, const mograd::Tensor& b);
  void (*eigen)(const float* a, const float* b, float* out, std::int64_t n);
};

const Op kOps[] = {
    {"add", 3, [](const mograd::Tensor& a, const mograd::Tensor& b) { return mograd::add(a, b); },
     [](const float* a, const float* b, float* out, std::int64_t n) { Array(out, n) = ConstArray(a, n) + ConstArray(b, n); }},
    {"sigmoid", 2, [](const mograd::Tensor& a, const mograd::Tensor&) { return mograd::sigmoid(a); },
     [](const float* a, const float*, float* out, std::int64_t n) { Array(out, n) = ConstArray(a, n).logistic(); }},
};

// Built once: filling 2 × 16M random values would otherwise dominate every call that
// Google Benchmark makes while sizing the iteration count.
struct Arrays {
  mograd::Tensor a, b, out;  // out: the reference's preallocated result
};
Arrays& arrays() {
  static Arrays x = [] {
    mograd::Generator gen(7);
    return Arrays{mograd::rand_uniform({kElements}, -4.0, 4.0, gen), mograd::rand_uniform({kElements}, -4.0, 4.0, gen),
                  mograd::Tensor::empty({kElements})};
  }();
  return x;
}

void reference(const Op& op, Arrays& x, int threads) {
  const float *a = x.a.data<float>(), *b = x.b.data<float>();
  float* out = x.out.data<float>();
#pragma omp parallel num_threads(threads)
  {
    std::int64_t t = omp_get_thread_num(), nt = omp_get_num_threads();
    std::int64_t begin = kElements * t / nt, end = kElements * (t + 1) / nt;
    op.eigen(a + begin, b + begin, out + begin, end - begin);
  }
}

template <class Body> void run(benchmark::State& state, const Op& op, Body body) {
  const int threads = use_threads(state);
  const std::string key = fmt::format("elementwise/{}/threads:{}", op.name, threads);
  Arrays& x = arrays();
  validate_once(key, [&] {
    reference(op, x, threads);
    expect_close(key, op.name, values(op.mograd(x.a, x.b)), values(x.out), 1e-6);
  });
  for (auto _ : state) body(op, x, threads);
  state.counters["GB"] = rate(double(op.arrays) * kElements * sizeof(float) / 1e9);
}

}  // namespace

void register_elementwise() {
  for (const Op& op : kOps) {
    Variant eigen{"raw_eigen", [&op](benchmark::State& s) {
                    run(s, op, [](const Op& op, Arrays& x, int threads) {
                      reference(op, x, threads);
                      benchmark::ClobberMemory();
                    });
                  }};
    Variant ours{"mograd", [&op](benchmark::State& s) {
                     run(s, op, [](const Op& op, Arrays& x, int) { benchmark::DoNotOptimize(op.mograd(x.a, x.b)); });
                   }};
    add_twins("elementwise", fmt::format("{}_16M", op.name), eigen, ours);
  }
}

}  // namespace bench
