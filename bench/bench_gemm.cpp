// float32 GEMM: mograd::matmul against Eigen's GEMM called directly on the same buffers.
// Both end in the same Eigen kernel, so the ratio isolates what mograd adds around it:
// shape checks, the output drawn from the caching pool, and the zero-fill before the
// accumulating product (matmul_into with beta = 0).
#include <Eigen/Core>
#include <fmt/format.h>

#include "bench/bench.h"
#include "tensor/ops_linalg.h"
#include "tensor/random.h"

namespace bench {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Dims {
  std::int64_t m, k, n;  // [M, K] · [K, N]
  std::string name() const { return fmt::format("{}x{}x{}", m, k, n); }
};

// The inputs both variants multiply, and the reference's preallocated output.
struct Operands {
  mograd::Tensor a, b, c;
  explicit Operands(const Dims& d) {
    mograd::Generator gen(42);
    a = mograd::rand_uniform({d.m, d.k}, -1.0, 1.0, gen);
    b = mograd::rand_uniform({d.k, d.n}, -1.0, 1.0, gen);
    c = mograd::Tensor::empty({d.m, d.n});
  }
};

void reference(const Dims& d, Operands& o) {
  Eigen::Map<const RowMajor> A(o.a.data<float>(), d.m, d.k), B(o.b.data<float>(), d.k, d.n);
  Eigen::Map<RowMajor> C(o.c.data<float>(), d.m, d.n);
  C.noalias() = A * B;
}

template <class Body> void run(benchmark::State& state, const Dims& d, Body body) {
  const int threads = use_threads(state);
  const std::string key = fmt::format("gemm/{}/threads:{}", d.name(), threads);
  Operands o(d);
  validate_once(key, [&] {
    reference(d, o);
    expect_close(key, "matmul(a, b)", values(mograd::matmul(o.a, o.b)), values(o.c), 1e-5);
  });
  for (auto _ : state) body(d, o);
  state.counters["GFLOP"] = rate(2.0 * d.m * d.n * d.k / 1e9);
}

}  // namespace

void register_gemm() {
  for (Dims d : {Dims{32, 256, 512}, Dims{128, 256, 512}, Dims{1024, 1024, 1024}}) {
    Variant eigen{"raw_eigen", [d](benchmark::State& s) {
                    run(s, d, [](const Dims& d, Operands& o) {
                      reference(d, o);
                      benchmark::ClobberMemory();
                    });
                  }};
    // The result dies at the end of the statement and its block goes back to the pool, as
    // a temporary does in a training step.
    Variant ours{"mograd", [d](benchmark::State& s) {
                     run(s, d, [](const Dims&, Operands& o) { benchmark::DoNotOptimize(mograd::matmul(o.a, o.b)); });
                   }};
    add_twins("gemm", d.name(), eigen, ours);
  }
}

}  // namespace bench
