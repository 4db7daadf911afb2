#include "tensor/conv1d.h"
#include "tensor/ops_elementwise.h"
#include "tensor/random.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace mograd {
namespace {

using test::throws_error;

constexpr std::int64_t B = 2, T = 9, Cin = 3, Cout = 4, K = 3;

// floor((T + 2p - d(K-1) - 1) / s) + 1, or 0 when the kernel does not fit.
std::int64_t expected_length(std::int64_t t, std::int64_t k, const Conv1dGeometry& g) {
  std::int64_t num = t + 2 * g.padding - g.dilation * (k - 1) - 1;
  return num < 0 ? 0 : num / g.stride + 1;
}

// y[b, t, o] = bias[o] + Σ_k Σ_c x[b, t·s + k·d − p, c] · w[k, c, o], zero outside x.
std::vector<double> naive_conv(const Tensor& x, const Tensor& w, const Tensor& bias, const Conv1dGeometry& g,
                               std::int64_t& tout) {
  const std::int64_t b_ = x.shape()[0], t_ = x.shape()[1], ci = x.shape()[2];
  const std::int64_t k_ = w.shape()[0], co = w.shape()[2];
  tout = expected_length(t_, k_, g);
  std::vector<double> xv = x.to_vector(), wv = w.to_vector(), bv = bias.defined() ? bias.to_vector() : std::vector<double>{};
  std::vector<double> y(static_cast<std::size_t>(b_ * tout * co), 0.0);
  for (std::int64_t b = 0; b < b_; ++b)
    for (std::int64_t t = 0; t < tout; ++t)
      for (std::int64_t o = 0; o < co; ++o) {
        double s = bias.defined() ? bv[o] : 0.0;
        for (std::int64_t k = 0; k < k_; ++k) {
          std::int64_t src = t * g.stride + k * g.dilation - g.padding;
          if (src < 0 || src >= t_) continue;
          for (std::int64_t c = 0; c < ci; ++c) s += xv[(b * t_ + src) * ci + c] * wv[(k * ci + c) * co + o];
        }
        y[(b * tout + t) * co + o] = s;
      }
  return y;
}

std::vector<Conv1dGeometry> geometries() {
  std::vector<Conv1dGeometry> gs;
  for (std::int64_t stride : {1, 2})
    for (std::int64_t padding : {0, 1, 2})
      for (std::int64_t dilation : {1, 2}) gs.push_back({stride, padding, dilation});
  return gs;
}

::testing::Message describe(const Conv1dGeometry& g) {
  return ::testing::Message() << "stride " << g.stride << " padding " << g.padding << " dilation " << g.dilation;
}

TEST(Conv1d, OutputLength) {
  for (const Conv1dGeometry& g : geometries())
    for (std::int64_t t : {1, 4, 5, 9, 10}) {
      SCOPED_TRACE(describe(g) << " T=" << t);
      EXPECT_EQ(conv1d_output_length(t, K, g), expected_length(t, K, g));
    }
  EXPECT_EQ(conv1d_output_length(9, 3, {1, 0, 1}), 7);
  EXPECT_EQ(conv1d_output_length(9, 3, {2, 1, 2}), 4);
  EXPECT_EQ(conv1d_output_length(2, 3, {1, 0, 1}), 0);
}

TEST(Conv1d, ForwardMatchesDirectLoop) {
  Tensor x = test::random_tensor({B, T, Cin}, 1), w = test::random_tensor({K, Cin, Cout}, 2);
  Tensor bias = test::random_tensor({Cout}, 3);
  for (const Conv1dGeometry& g : geometries())
    for (bool with_bias : {false, true}) {
      SCOPED_TRACE(describe(g) << (with_bias ? " with bias" : " no bias"));
      Tensor bb = with_bias ? bias : Tensor();
      std::int64_t tout = 0;
      std::vector<double> want = naive_conv(x, w, bb, g, tout);
      ASSERT_GT(tout, 0);
      Tensor y = conv1d_forward(x, w, bb, g);
      ASSERT_EQ(y.shape(), (Shape{B, tout, Cout}));
      test::expect_close(y.to_vector(), want, 1e-14);
    }
}

TEST(Conv1d, ForwardFloat32AndOtherKernelSizes) {
  for (std::int64_t k : {1, 2, 5}) {
    SCOPED_TRACE(k);
    Tensor x = test::random_tensor({3, 11, 2}, 4, Dtype::f32), w = test::random_tensor({k, 2, 5}, 5, Dtype::f32);
    Tensor bias = test::random_tensor({5}, 6, Dtype::f32);
    const Conv1dGeometry g{2, 1, 2};
    std::int64_t tout = 0;
    std::vector<double> want = naive_conv(x, w, bias, g, tout);
    Tensor y = conv1d_forward(x, w, bias, g);
    EXPECT_EQ(y.dtype(), Dtype::f32);
    ASSERT_EQ(y.shape(), (Shape{3, tout, 5}));
    test::expect_close(y.to_vector(), want, 1e-5);
  }
}

TEST(Conv1d, ThreeKernelsAreAdjoint) {
  // <conv(x, w), gy> == <x, input_grad(gy, w)> == <w, weight_grad(x, gy)>
  for (int threads : {1, 2}) {
    test::ThreadCount tc(threads);
    for (const Conv1dGeometry& g : geometries()) {
      SCOPED_TRACE(describe(g) << " threads " << threads);
      Tensor x = test::random_tensor({B, T, Cin}, 10), w = test::random_tensor({K, Cin, Cout}, 11);
      const std::int64_t tout = expected_length(T, K, g);
      Tensor gy = test::random_tensor({B, tout, Cout}, 12);
      Tensor gx = conv1d_input_grad(gy, w, T, g);
      Tensor gw = conv1d_weight_grad(x, gy, K, g);
      ASSERT_EQ(gx.shape(), x.shape());
      ASSERT_EQ(gw.shape(), w.shape());
      double forward = test::dot(conv1d_forward(x, w, Tensor(), g), gy);
      EXPECT_NEAR(test::dot(x, gx), forward, 1e-10);
      EXPECT_NEAR(test::dot(w, gw), forward, 1e-10);
      EXPECT_GT(std::abs(forward), 1e-3);  // a nontrivial identity
    }
  }
}

TEST(Conv1d, InputGradOfAnUnreachedFrameIsZero) {
  // Stride 2 with T=10, K=3 and no padding uses frames 0..8: frame 9 gets no gradient.
  const Conv1dGeometry g{2, 0, 1};
  Tensor w = test::random_tensor({K, Cin, Cout}, 20);
  Tensor gy = test::random_tensor({1, expected_length(10, K, g), Cout}, 21);
  Tensor gx = conv1d_input_grad(gy, w, 10, g);
  for (std::int64_t c = 0; c < Cin; ++c) EXPECT_EQ(gx.at({0, 9, c}), 0.0);
  EXPECT_NE(gx.at({0, 8, 0}), 0.0);
}

TEST(Conv1d, LargerBatchIsConsistentAcrossThreadCounts) {
  Tensor x = test::random_tensor({8, 40, 6}, 30), w = test::random_tensor({3, 6, 5}, 31);
  Tensor bias = test::random_tensor({5}, 32);
  const Conv1dGeometry g{1, 1, 2};
  std::int64_t tout = 0;
  std::vector<double> want = naive_conv(x, w, bias, g, tout);
  for (int threads : {1, 2}) {
    test::ThreadCount tc(threads);
    test::expect_close(conv1d_forward(x, w, bias, g).to_vector(), want, 1e-13);
  }
}

// The fused activation: elu(conv) with the ELU in the epilogue of each block, against the
// two ops one after the other, at 1 and 2 threads (float64, so only the order of the ELU's
// own rounding could differ).
TEST(Conv1d, EluEpilogueMatchesEluOfTheConvolution) {
  Tensor x = test::random_tensor({8, 40, 6}, 33), w = test::random_tensor({3, 6, 5}, 34);
  Tensor bias = test::random_tensor({5}, 35);
  const Conv1dGeometry g{1, 1, 1};
  const std::vector<double> want = elu(conv1d_forward(x, w, bias, g), 0.7).to_vector();
  for (int threads : {1, 2}) {
    test::ThreadCount tc(threads);
    test::expect_close(conv1d_elu_forward(x, w, bias, g, 0.7).to_vector(), want, 1e-15);
  }
}

// The end frames of many sequences share one GEMM, grouped by the shapes alone: the same
// bits at 1 and 2 threads, also in the columns past the last whole packet (Eigen's), and
// for the input gradient, which runs the same kernel.
TEST(Conv1d, GatheredEndFramesGiveTheSameBitsAtAnyThreadCount) {
  Tensor x = test::random_tensor({40, 24, 20}, 36).to(Dtype::f32), w = test::random_tensor({3, 20, 19}, 37).to(Dtype::f32);
  Tensor bias = test::random_tensor({19}, 38).to(Dtype::f32), gy = test::random_tensor({40, 24, 19}, 39).to(Dtype::f32);
  const Conv1dGeometry g{1, 1, 1};
  auto run = [&](int threads) {
    test::ThreadCount tc(threads);
    std::vector<double> out = conv1d_forward(x, w, bias, g).to_vector(), gx = conv1d_input_grad(gy, w, 24, g).to_vector();
    out.insert(out.end(), gx.begin(), gx.end());
    return out;
  };
  EXPECT_EQ(run(1), run(2));
}

TEST(Conv1d, Errors) {
  Tensor x = Tensor::zeros(Shape{B, T, Cin}), w = Tensor::zeros(Shape{K, Cin, Cout});
  const Conv1dGeometry g{};
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, Tensor::zeros(Shape{K, Cin + 1, Cout}), Tensor(), g); },
                           {"[conv1d]", "[2, 9, 3]", "[3, 4, 4]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(Tensor::zeros(Shape{B, 2, Cin}), w, Tensor(), g); },
                           {"[conv1d]", "too short", "[2, 2, 3]"}));
  // Dilation 4 needs 9 frames; padding 0 with T=8 is one short.
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(Tensor::zeros(Shape{B, 8, Cin}), w, Tensor(), {1, 0, 4}); },
                           {"[conv1d]", "too short"}));
  EXPECT_NO_THROW((void)conv1d_forward(Tensor::zeros(Shape{B, 9, Cin}), w, Tensor(), {1, 0, 4}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, w, Tensor(), {0, 0, 1}); }, {"[conv1d]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, w, Tensor(), {1, -1, 1}); }, {"[conv1d]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, w, Tensor(), {1, 0, 0}); }, {"[conv1d]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(Tensor::zeros(Shape{T, Cin}), w, Tensor(), g); },
                           {"[conv1d]", "[9, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, w, Tensor::zeros(Shape{Cout + 1}), g); }, {"[conv1d]", "[5]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, Tensor::zeros(Shape{K, Cin, Cout}, Dtype::f64), Tensor(), g); },
                           {"[conv1d]", "float64"}));
}

TEST(Conv1d, BiasOfTheWrongDtypeThrows) {
  // Must surface as mograd::Error on any thread count (not escape a parallel region).
  for (int threads : {1, 2}) {
    test::ThreadCount tc(threads);
    Tensor x = Tensor::zeros(Shape{B, T, Cin}), w = Tensor::zeros(Shape{K, Cin, Cout});
    EXPECT_TRUE(throws_error([&] { (void)conv1d_forward(x, w, Tensor::zeros(Shape{Cout}, Dtype::f64), {}); },
                             {"[conv1d]", "float64"}))
        << threads << " threads";
  }
}

TEST(Conv1d, GradientErrors) {
  Tensor w = Tensor::zeros(Shape{K, Cin, Cout});
  const Conv1dGeometry g{};
  // Tout for T=9, K=3 is 7, not 6.
  EXPECT_TRUE(throws_error([&] { (void)conv1d_input_grad(Tensor::zeros(Shape{B, 6, Cout}), w, T, g); },
                           {"[conv1d_input_grad]", "[2, 6, 4]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_input_grad(Tensor::zeros(Shape{B, 7, Cout + 1}), w, T, g); },
                           {"[conv1d_input_grad]", "[2, 7, 5]", "[3, 3, 4]"}));
  Tensor x = Tensor::zeros(Shape{B, T, Cin});
  EXPECT_TRUE(throws_error([&] { (void)conv1d_weight_grad(x, Tensor::zeros(Shape{B, 6, Cout}), K, g); },
                           {"[conv1d_weight_grad]", "[2, 6, 4]"}));
  EXPECT_TRUE(throws_error([&] { (void)conv1d_weight_grad(x, Tensor::zeros(Shape{B + 1, 7, Cout}), K, g); },
                           {"[conv1d_weight_grad]", "[2, 9, 3]", "[3, 7, 4]"}));
}

}  // namespace
}  // namespace mograd

namespace mograd {
namespace {

// The three kernels give the same bits at 1 and 2 threads (work is split over outputs that
// do not overlap, and batch sums go in fixed chunks in a fixed order).
TEST(Conv1dDeterminism, SameBitsAtOneAndTwoThreads) {
  Generator g(3);
  for (Conv1dGeometry geo : {Conv1dGeometry{1, 1, 1}, Conv1dGeometry{2, 1, 1}, Conv1dGeometry{1, 2, 2}}) {
    Tensor x = rand_normal({32, 200, 64}, 0, 1, g), w = rand_normal({3, 64, 64}, 0, 0.1, g), b = rand_normal({64}, 0, 1, g);
    std::int64_t out = conv1d_output_length(200, 3, geo);
    Tensor gy = rand_normal({32, out, 64}, 0, 1, g);
    std::vector<std::vector<double>> results[2];
    for (int threads : {1, 2}) {
      test::ThreadCount scoped(threads);
      results[threads - 1] = {conv1d_forward(x, w, b, geo).to_vector(), conv1d_input_grad(gy, w, 200, geo).to_vector(),
                              conv1d_weight_grad(x, gy, 3, geo).to_vector()};
    }
    for (int k = 0; k < 3; ++k) EXPECT_EQ(results[0][k], results[1][k]) << "kernel " << k << " stride " << geo.stride;
  }
}

}  // namespace
}  // namespace mograd
