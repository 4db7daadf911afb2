// One row times a weight matrix, y = x·W (batch 1: the streamed cleaner's products), at the
// cleaner's shapes: [x | h]·[W_ih; W_hh] of the first cell (153 features + 128 units → 4 × 128
// gates), of the others (256 → 512), the dense output (128 → 51), and a 32 × 256 product whose
// 32 KB of weights stay in L1 (the arithmetic's own limit). The reference is Eigen's
// matrix-vector product on the row-major weights; mograd is PackedMatrix, float32 and bf16.
// The counter is bytes of weights read per second, what these products are bound by (or
// not: README and RESULTS.md).
#include <fmt/format.h>

#include <vector>

#include <Eigen/Core>

#include "bench/bench.h"
#include "tensor/packed_gemv.h"
#include "tensor/random.h"

namespace bench {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Problem {
  mograd::Tensor w;
  std::vector<float> x, y;
  Problem(std::int64_t K, std::int64_t N) : w(mograd::Tensor::empty({K, N})), x(K), y(N) {
    mograd::Generator gen(3);
    for (std::int64_t i = 0; i < K * N; ++i) w.data<float>()[i] = static_cast<float>(gen.uniform(-0.1, 0.1));
    for (float& v : x) v = static_cast<float>(gen.uniform(-1, 1));
  }
  Eigen::Map<const RowMajor> matrix() const { return {w.data<float>(), w.shape()[0], w.shape()[1]}; }
};

std::vector<float> eigen_product(const Problem& p) {
  std::vector<float> y(p.y.size());
  Eigen::Map<Eigen::RowVectorXf>(y.data(), static_cast<Eigen::Index>(y.size())).noalias() =
      Eigen::Map<const Eigen::RowVectorXf>(p.x.data(), static_cast<Eigen::Index>(p.x.size())) * p.matrix();
  return y;
}

void run(benchmark::State& state, std::int64_t K, std::int64_t N, bool packed, mograd::WeightFormat format) {
  use_threads(state);
  Problem p(K, N);
  const std::string key = fmt::format("packed_gemv/{}x{}/{}", K, N, weight_format_name(format));
  const mograd::PackedMatrix m(p.w, format);
  validate_once(key, [&] {
    m.multiply(p.x.data(), p.y.data());
    expect_close(key, "y", p.y, eigen_product(p), format == mograd::WeightFormat::f32 ? 1e-5 : 1e-2);
  });
  Eigen::Map<const Eigen::RowVectorXf> x(p.x.data(), K);
  Eigen::Map<Eigen::RowVectorXf> y(p.y.data(), N);
  const auto w = p.matrix();
  for (auto _ : state) {
    if (packed)
      m.multiply(p.x.data(), p.y.data());
    else
      y.noalias() = x * w;
    benchmark::DoNotOptimize(p.y.data());
    benchmark::ClobberMemory();
  }
  state.counters["weight_bytes"] = rate(static_cast<double>(packed ? m.bytes() : K * N * 4));
}

}  // namespace

void register_packed_gemv() {
  using mograd::WeightFormat;
  for (auto [K, N] : std::vector<std::pair<std::int64_t, std::int64_t>>{{281, 512}, {256, 512}, {128, 51}, {32, 256}})
    for (WeightFormat f : {WeightFormat::f32, WeightFormat::bf16}) {
      const std::string name = fmt::format("{}x{}{}", K, N, f == WeightFormat::bf16 ? "_bf16" : "");
      add_twins("packed_gemv", name, {"reference", [=](benchmark::State& s) { run(s, K, N, false, f); }},
                {"mograd", [=](benchmark::State& s) { run(s, K, N, true, f); }}, {1});
    }
}

}  // namespace bench
