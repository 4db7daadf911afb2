// PackedMatrix (batch-1 products on packed weights): float32 against a float64 reference
// at every panel width and ragged shape, bf16 against the same reference on the bf16-rounded
// operands (so only the float32 accumulation may differ), and bf16 rounding itself.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "tensor/packed_gemv.h"
#include "tensor/random.h"

namespace mograd {
namespace {

struct Problem {
  Tensor w;
  std::vector<float> x;
};

Problem random_problem(std::int64_t K, std::int64_t N, std::uint64_t seed) {
  Generator gen(seed);
  Problem p{Tensor::empty({K, N}), std::vector<float>(static_cast<std::size_t>(K))};
  float* w = p.w.data<float>();
  for (std::int64_t i = 0; i < K * N; ++i) w[i] = static_cast<float>(gen.uniform(-1, 1));
  for (float& v : p.x) v = static_cast<float>(gen.uniform(-1, 1));
  return p;
}

// y_j = Σ_k round(x_k)·round(w_kj) in float64, and Σ_k |x_k·w_kj| (the error's scale).
std::pair<std::vector<double>, std::vector<double>> reference(const Problem& p, float (*round)(float)) {
  const std::int64_t K = p.w.shape()[0], N = p.w.shape()[1];
  std::vector<double> y(static_cast<std::size_t>(N), 0.0), scale(static_cast<std::size_t>(N), 0.0);
  for (std::int64_t k = 0; k < K; ++k)
    for (std::int64_t j = 0; j < N; ++j) {
      const double t = static_cast<double>(round(p.x[k])) * round(p.w.data<float>()[k * N + j]);
      y[j] += t;
      scale[j] += std::fabs(t);
    }
  return {y, scale};
}

float as_is(float v) { return v; }
float bf16_rounded(float v) { return from_bf16(to_bf16(v)); }

// Shapes that cut the columns into every panel width (16, 8, 4, 2, 1 packets and padding)
// and give bf16 an odd K (a zero row completes the last pair).
const std::vector<std::pair<std::int64_t, std::int64_t>> kShapes{{1, 1},    {3, 17},   {64, 51},  {101, 300},
                                                                 {256, 512}, {255, 1000}, {7, 16}};

TEST(PackedGemv, Float32MatchesTheReferenceAtEveryShape) {
  for (const auto& [K, N] : kShapes) {
    const Problem p = random_problem(K, N, static_cast<std::uint64_t>(K * 1000 + N));
    const PackedMatrix m(p.w, WeightFormat::f32);
    EXPECT_EQ(m.bytes() % 4, 0);
    EXPECT_GE(m.bytes(), K * N * 4);
    std::vector<float> y(static_cast<std::size_t>(N), 7.f);
    m.multiply(p.x.data(), y.data());
    const auto [want, scale] = reference(p, as_is);
    for (std::int64_t j = 0; j < N; ++j)
      ASSERT_NEAR(y[j], want[j], 1e-6 * scale[j] + 1e-7) << K << "x" << N << " column " << j;
    // Accumulating adds the same product to what y held.
    std::vector<float> acc(static_cast<std::size_t>(N), 0.5f);
    m.multiply(p.x.data(), acc.data(), true);
    for (std::int64_t j = 0; j < N; ++j) ASSERT_EQ(acc[j], 0.5f + y[j]) << K << "x" << N << " column " << j;
  }
}

TEST(PackedGemv, Bf16MatchesTheReferenceOnRoundedOperandsAndHalvesTheBytes) {
  for (const auto& [K, N] : kShapes) {
    const Problem p = random_problem(K, N, static_cast<std::uint64_t>(K * 7 + N));
    const PackedMatrix m(p.w, WeightFormat::bf16);
    const PackedMatrix f(p.w, WeightFormat::f32);
    // bf16 streams 2 bytes a weight where float32 streams 4, padded to whole pairs of rows
    // and 16-column packets (float32 pads to its own, ISA-dependent, packet width).
    EXPECT_EQ(m.bytes(), (K + 1) / 2 * 2 * ((N + 15) / 16 * 16) * 2) << K << "x" << N;
    if (K * N >= 100000) {
      EXPECT_LT(static_cast<double>(m.bytes()) / static_cast<double>(f.bytes()), 0.51) << K << "x" << N;
    }
    std::vector<float> y(static_cast<std::size_t>(N));
    m.multiply(p.x.data(), y.data());
    const auto [want, scale] = reference(p, bf16_rounded);
    const auto [exact, unused] = reference(p, as_is);
    double worst_rounding = 0;
    for (std::int64_t j = 0; j < N; ++j) {
      ASSERT_NEAR(y[j], want[j], 1e-6 * scale[j] + 1e-7) << K << "x" << N << " column " << j;
      worst_rounding = std::max(worst_rounding, std::fabs(y[j] - exact[j]) / (scale[j] + 1e-30));
    }
    // bf16 keeps 8 bits: each product is off by at most ~2^-8 of its size.
    EXPECT_LT(worst_rounding, 1.0 / 128) << K << "x" << N;
  }
}

TEST(PackedGemv, Bf16RoundsToNearestEven) {
  EXPECT_EQ(to_bf16(1.0f), 0x3f80);
  EXPECT_EQ(from_bf16(0x3f80), 1.0f);
  // 1 + 2^-8 lies halfway between 1 and 1 + 2^-7: ties go to the even mantissa (1).
  EXPECT_EQ(to_bf16(1.0f + 0x1p-8f), 0x3f80);
  // 1 + 3·2^-8 lies halfway between 1 + 2^-7 and 1 + 2^-6: to the even one, 1 + 2^-6.
  EXPECT_EQ(from_bf16(to_bf16(1.0f + 3 * 0x1p-8f)), 1.0f + 0x1p-6f);
  EXPECT_EQ(from_bf16(to_bf16(1.0f + 0x1p-8f + 0x1p-12f)), 1.0f + 0x1p-7f);  // above halfway: up
  EXPECT_EQ(from_bf16(to_bf16(-2.5f)), -2.5f);
  EXPECT_TRUE(std::isinf(from_bf16(to_bf16(std::numeric_limits<float>::infinity()))));
  EXPECT_TRUE(std::isnan(from_bf16(to_bf16(std::numeric_limits<float>::quiet_NaN()))));
  // The largest float rounds up past bf16's largest finite value: to infinity, as IEEE does.
  EXPECT_TRUE(std::isinf(from_bf16(to_bf16(std::numeric_limits<float>::max()))));
}

TEST(PackedGemv, RejectsWhatItCannotPack) {
  EXPECT_THROW(PackedMatrix(Tensor::empty({2, 3, 4}), WeightFormat::f32), Error);
  EXPECT_THROW(PackedMatrix(Tensor::empty({2, 3}, Dtype::f64), WeightFormat::bf16), Error);
}

}  // namespace
}  // namespace mograd
