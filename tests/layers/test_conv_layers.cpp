// Conv1D, MaxPool1D, Upsample1D, the activation modules, Dropout and Sequential, against
// the tensor kernel and against loops written out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "layers/activations.h"
#include "layers/conv.h"
#include "layers/linear.h"
#include "layers/pooling.h"
#include "layers/sequential.h"
#include "tensor/conv1d.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

constexpr Dtype f64 = Dtype::f64;

void expect_close(const Tensor& got, const std::vector<double>& want, double tol = 1e-12) {
  std::vector<double> g = got.to_vector();
  ASSERT_EQ(g.size(), want.size());
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(g[i], want[i], tol) << "at flat index " << i;
}

// --- Conv1D ------------------------------------------------------------------------------

TEST(Conv1D, ParametersAreKCinCoutAndNamed) {
  Generator g(1);
  Conv1D conv(3, 5, 4, g);
  EXPECT_EQ(conv.weight().shape(), (Shape{4, 3, 5}));
  ASSERT_NE(conv.bias(), nullptr);
  EXPECT_EQ(conv.bias()->shape(), (Shape{5}));
  auto named = conv.named_parameters();
  ASSERT_EQ(named.size(), 2u);
  EXPECT_EQ(named[0].first, "weight");
  EXPECT_EQ(named[1].first, "bias");
  EXPECT_EQ(conv.parameter_count(), 4 * 3 * 5 + 5);
  Conv1D no_bias(3, 5, 4, g, {.bias = false});
  EXPECT_EQ(no_bias.bias(), nullptr);
  EXPECT_EQ(no_bias.parameter_count(), 60);
  EXPECT_EQ(conv.describe(), "Conv1D(3 -> 5, kernel 4)");
  EXPECT_EQ(Conv1D(3, 5, 3, g, {.stride = 2, .padding = 1, .bias = false}).describe(), "Conv1D(3 -> 5, kernel 3, stride 2, padding 1, no bias)");
}

TEST(Conv1D, InitIsKaimingUniformWithFanInCinTimesK) {
  Generator g(2);
  const std::int64_t cin = 16, k = 3, cout = 64;
  Conv1D conv(cin, cout, k, g);
  const double bound = 1.0 / std::sqrt(static_cast<double>(cin * k));
  for (const Tensor& t : {conv.weight().value(), conv.bias()->value()}) {
    double lo = 1, hi = -1;
    for (double v : t.to_vector()) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    EXPECT_GE(lo, -bound);
    EXPECT_LE(hi, bound);
  }
  // A uniform law on [-b, b] has variance b²/3; 3072 draws pin it to a few percent.
  double sq = 0;
  for (double v : conv.weight().value().to_vector()) sq += v * v;
  EXPECT_NEAR(sq / static_cast<double>(conv.weight().numel()), bound * bound / 3.0, 0.1 * bound * bound / 3.0);
  // Seeded: the same generator state gives the same layer.
  Generator a(9), b(9);
  EXPECT_EQ(Conv1D(4, 2, 3, a).weight().value().to_vector(), Conv1D(4, 2, 3, b).weight().value().to_vector());
}

TEST(Conv1D, OutputLengthFollowsTheGeometry) {
  Generator g(3);
  struct Case {
    std::int64_t t, k, stride, padding, dilation, expected;
  };
  for (Case c : {Case{64, 3, 1, 1, 1, 64}, Case{64, 3, 2, 1, 1, 32}, Case{200, 3, 2, 0, 1, 99}, Case{9, 3, 2, 2, 2, 5},
                 Case{7, 3, 2, 1, 1, 4}, Case{5, 5, 1, 0, 1, 1}}) {
    Conv1D conv(2, 3, c.k, g, {.stride = c.stride, .padding = c.padding, .dilation = c.dilation, .dtype = f64});
    Var y = conv(Var(random_tensor({2, c.t, 2}, 1)));
    EXPECT_EQ(y.shape(), (Shape{2, c.expected, 3})) << "T " << c.t << " K " << c.k << " stride " << c.stride;
    EXPECT_EQ(conv.output_length(c.t), c.expected);
  }
}

TEST(Conv1D, MatchesTheTensorKernelAndALoop) {
  Generator g(4);
  const std::int64_t B = 2, T = 9, Cin = 3, Cout = 4, K = 3;
  Conv1D conv(Cin, Cout, K, g, {.stride = 2, .padding = 1, .dtype = f64});
  Tensor x = random_tensor({B, T, Cin}, 5);
  Var y = conv(Var(x));
  const Conv1dGeometry geo{.stride = 2, .padding = 1, .dilation = 1};
  Tensor want = conv1d_forward(x, conv.weight().value(), conv.bias()->value(), geo);
  expect_close(y.value(), want.to_vector());
  // y[b, t, o] = bias[o] + Σ_k Σ_c x[b, 2t + k − 1, c] · w[k, c, o]
  const std::int64_t Tout = y.shape()[1];
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t t = 0; t < Tout; ++t)
      for (std::int64_t o = 0; o < Cout; ++o) {
        double s = conv.bias()->value().at({o});
        for (std::int64_t k = 0; k < K; ++k) {
          std::int64_t src = 2 * t + k - 1;
          if (src < 0 || src >= T) continue;
          for (std::int64_t c = 0; c < Cin; ++c) s += x.at({b, src, c}) * conv.weight().value().at({k, c, o});
        }
        EXPECT_NEAR(y.value().at({b, t, o}), s, 1e-12);
      }
}

TEST(Conv1D, GradientsReachTheParameters) {
  Generator g(5);
  Conv1D conv(2, 3, 3, g, {.padding = 1, .dtype = f64});
  Tensor x = random_tensor({2, 5, 2}, 6);
  Var xv(x, true);
  backward(sum(conv(xv)));
  Tensor ones = Tensor::ones({2, 5, 3}, f64);
  const Conv1dGeometry geo{.stride = 1, .padding = 1, .dilation = 1};
  expect_close(conv.weight().grad().value(), conv1d_weight_grad(x, ones, 3, geo).to_vector());
  expect_close(conv.bias()->grad().value(), {10, 10, 10});
  expect_close(xv.grad().value(), conv1d_input_grad(ones, conv.weight().value(), 5, geo).to_vector());
}

TEST(Conv1D, ErrorsNameTheLayerAndTheShapes) {
  Generator g(6);
  Conv1D conv(3, 2, 5, g);
  EXPECT_NE(error_of([&] { conv(Var(Tensor::zeros({2, 8, 4}))); }).find("expected input [B, T, 3], got [2, 8, 4]"), std::string::npos);
  EXPECT_NE(error_of([&] { conv(Var(Tensor::zeros({8, 3}))); }).find("[Conv1D]"), std::string::npos);
  EXPECT_NE(error_of([&] { conv(Var(Tensor::zeros({1, 4, 3}))); }).find("too short"), std::string::npos);
  EXPECT_NE(error_of([&] { Conv1D(3, 2, 3, g, {.stride = 0}); }).find("stride"), std::string::npos);
  EXPECT_NE(error_of([&] { conv.apply(Var(Tensor::zeros({1, 8, 3})), Var(Tensor::zeros({3, 3, 2})), Var()); }).find("weight [5, 3, 2]"),
            std::string::npos);
}

// --- MaxPool1D -----------------------------------------------------------------------------

// y[b, t, c] = max_j x[b, t·s + j, c], and the index of the first maximum.
std::vector<double> naive_max_pool(const Tensor& x, std::int64_t k, std::int64_t s, std::vector<std::int64_t>* argmax = nullptr) {
  const std::int64_t B = x.shape()[0], T = x.shape()[1], C = x.shape()[2];
  const std::int64_t out = (T - k) / s + 1;
  std::vector<double> y;
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t t = 0; t < out; ++t)
      for (std::int64_t c = 0; c < C; ++c) {
        std::int64_t best = t * s;
        for (std::int64_t j = 1; j < k; ++j)
          if (x.at({b, t * s + j, c}) > x.at({b, best, c})) best = t * s + j;
        y.push_back(x.at({b, best, c}));
        if (argmax) argmax->push_back((b * T + best) * C + c);
      }
  return y;
}

TEST(MaxPool1D, MatchesALoopForTiledOverlappingAndGappedWindows) {
  struct Case {
    std::int64_t t, k, s;
  };
  for (Case c : {Case{8, 2, 2}, Case{7, 2, 2}, Case{9, 3, 2}, Case{10, 2, 3}, Case{6, 3, 1}}) {
    Tensor x = random_tensor({2, c.t, 3}, 10 + c.t);
    MaxPool1D pool(c.k, c.s);
    Var xv(x, true);
    Var y = pool(xv);
    EXPECT_EQ(y.shape(), (Shape{2, (c.t - c.k) / c.s + 1, 3})) << c.t << " " << c.k << " " << c.s;
    std::vector<std::int64_t> argmax;
    expect_close(y.value(), naive_max_pool(x, c.k, c.s, &argmax));
    // The gradient of Σ y goes to each window's maximum (counted once per window it wins).
    backward(sum(y));
    std::vector<double> want(static_cast<std::size_t>(x.numel()), 0.0);
    for (std::int64_t i : argmax) want[static_cast<std::size_t>(i)] += 1.0;
    expect_close(xv.grad().value(), want);
  }
}

TEST(MaxPool1D, FloorsOddLengthsLikePyTorch) {
  // T = 7, kernel = stride = 2: windows {0,1}, {2,3}, {4,5}; frame 6 is dropped.
  Tensor x = Tensor::from({1, 5, 2, 0, 3, 3, 100}, {1, 7, 1}, f64);
  Var xv(x, true);
  Var y = MaxPool1D(2)(xv);
  expect_close(y.value(), {5, 2, 3});
  backward(sum(y));
  expect_close(xv.grad().value(), {0, 1, 1, 0, 1, 0, 0});  // ties go to the earlier frame
  EXPECT_EQ(max_pool1d_output_length(7, 2, 2), 3);
  EXPECT_NE(error_of([] { MaxPool1D(4)(Var(Tensor::zeros({1, 3, 2}))); }).find("fewer frames than the kernel"), std::string::npos);
  EXPECT_NE(error_of([] { MaxPool1D(2)(Var(Tensor::zeros({3, 2}))); }).find("[B, T, C]"), std::string::npos);
  EXPECT_EQ(MaxPool1D(2).describe(), "MaxPool1D(kernel 2)");
}

// --- Upsample1D ----------------------------------------------------------------------------

// PyTorch's upsample_linear1d (align_corners=False) written out:
//   src = max(0, (t + 0.5) / scale − 0.5); i0 = ⌊src⌋; i1 = i0 + (i0 < T − 1); λ = src − i0
std::vector<double> pytorch_linear_upsample(const Tensor& x, std::int64_t scale) {
  const std::int64_t B = x.shape()[0], T = x.shape()[1], C = x.shape()[2];
  std::vector<double> y;
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t t = 0; t < T * scale; ++t)
      for (std::int64_t c = 0; c < C; ++c) {
        double src = (static_cast<double>(t) + 0.5) / static_cast<double>(scale) - 0.5;
        if (src < 0) src = 0;
        auto i0 = static_cast<std::int64_t>(src);
        std::int64_t i1 = i0 + (i0 < T - 1 ? 1 : 0);
        double l1 = src - static_cast<double>(i0), l0 = 1.0 - l1;
        y.push_back(l0 * x.at({b, i0, c}) + l1 * x.at({b, i1, c}));
      }
  return y;
}

TEST(Upsample1D, NearestRepeatsEachFrame) {
  for (std::int64_t scale : {1, 2, 3}) {
    Tensor x = random_tensor({2, 4, 3}, 20 + scale);
    Var y = Upsample1D(scale)(Var(x));
    ASSERT_EQ(y.shape(), (Shape{2, 4 * scale, 3}));
    for (std::int64_t b = 0; b < 2; ++b)
      for (std::int64_t t = 0; t < 4 * scale; ++t)
        for (std::int64_t c = 0; c < 3; ++c) EXPECT_EQ(y.value().at({b, t, c}), x.at({b, t / scale, c}));
  }
  Var xv(random_tensor({1, 3, 2}, 3), true);
  backward(sum(Upsample1D(2)(xv)));
  expect_close(xv.grad().value(), std::vector<double>(6, 2.0));
}

TEST(Upsample1D, LinearFollowsPyTorchsFormula) {
  // nn.Upsample(scale_factor=2, mode='linear') on [0, 1, 2]: edges clamped.
  Var y = Upsample1D(2, UpsampleMode::linear)(Var(Tensor::from({0, 1, 2}, {1, 3, 1}, f64)));
  expect_close(y.value(), {0, 0.25, 0.75, 1.25, 1.75, 2});
  for (std::int64_t scale : {2, 3, 4}) {
    for (std::int64_t T : {1, 2, 5}) {
      Tensor x = random_tensor({2, T, 3}, 30 + scale * 10 + T);
      Var out = upsample1d(Var(x), scale, UpsampleMode::linear);
      ASSERT_EQ(out.shape(), (Shape{2, T * scale, 3}));
      expect_close(out.value(), pytorch_linear_upsample(x, scale), 1e-14);
    }
  }
}

TEST(Upsample1D, LinearGradientSpreadsTheInterpolationWeights) {
  // d Σ y / d x[i] = Σ over outputs of the weight x[i] has in them; each output's weights sum to 1.
  Var xv(random_tensor({1, 4, 1}, 7), true);
  backward(sum(upsample1d(xv, 2, UpsampleMode::linear)));
  // Outputs: x0, .75x0+.25x1, .25x0+.75x1, .75x1+.25x2, .25x1+.75x2, .75x2+.25x3, .25x2+.75x3, x3
  expect_close(xv.grad().value(), {2, 2, 2, 2}, 1e-14);
  // ×3 on 2 frames: x0, x0, 2/3x0+1/3x1, 1/3x0+2/3x1, x1, x1
  Var x2(random_tensor({1, 2, 1}, 8), true);
  backward(sum(square(upsample1d(x2, 3, UpsampleMode::linear))));
  const double a = x2.value().at({0, 0, 0}), b = x2.value().at({0, 1, 0});
  const double y2 = 2 * a / 3 + b / 3, y3 = a / 3 + 2 * b / 3;
  expect_close(x2.grad().value(), {4 * a + 2 * y2 * 2 / 3 + 2 * y3 / 3, 4 * b + 2 * y2 / 3 + 2 * y3 * 2 / 3}, 1e-13);
  EXPECT_NE(error_of([] { Upsample1D(0); }).find("positive integer"), std::string::npos);
}

// --- activations, Dropout, Sequential ------------------------------------------------------

TEST(Activations, ModulesApplyTheirOps) {
  Tensor x = random_tensor({2, 3, 2}, 40);
  Var xv(x);
  expect_close(ELU(0.5)(xv).value(), elu(xv, 0.5).value().to_vector());
  expect_close(LeakyReLU(0.2)(xv).value(), leaky_relu(xv, 0.2).value().to_vector());
  expect_close(Sigmoid()(xv).value(), sigmoid(xv).value().to_vector());
  expect_close(Tanh()(xv).value(), tanh(xv).value().to_vector());
  EXPECT_EQ(LeakyReLU().describe(), "LeakyReLU(slope 0.01)");
}

TEST(Dropout, DropsAFractionPAndRescalesInTrainingOnly) {
  Generator g(41);
  Dropout drop(0.3, g);
  Tensor x = Tensor::ones({100, 100}, f64);
  Var y = drop(Var(x));
  int zeros = 0;
  for (double v : y.value().to_vector()) {
    if (v == 0.0) ++zeros;
    else EXPECT_NEAR(v, 1.0 / 0.7, 1e-12);
  }
  EXPECT_NEAR(zeros / 10000.0, 0.3, 0.02);
  drop.eval();
  expect_close(drop(Var(x)).value(), x.to_vector());
  // Seeded: the same generator state draws the same mask.
  Generator a(5), b(5);
  EXPECT_EQ(dropout(Var(x), 0.5, true, a).value().to_vector(), dropout(Var(x), 0.5, true, b).value().to_vector());
  expect_close(dropout(Var(x), 1.0, true, a).value(), std::vector<double>(10000, 0.0));
  // The mask multiplies the gradient too.
  Var xv(Tensor::ones({4, 4}, f64), true);
  Var yd = dropout(xv, 0.5, true, a);
  backward(sum(yd));
  expect_close(xv.grad().value(), yd.value().to_vector());
}

TEST(Sequential, ChainsItsModulesAndNamesThemByPosition) {
  Generator g(50);
  Sequential seq;
  auto conv = seq.emplace<Conv1D>(2, 4, 3, g, Conv1DOptions{.padding = 1, .dtype = f64});
  seq.emplace<ELU>();
  auto lin = seq.add(std::make_shared<Linear>(4, 1, g, LinearOptions{.dtype = f64}));
  EXPECT_EQ(seq.size(), 3u);
  std::vector<std::string> names;
  for (auto& [n, p] : seq.named_parameters()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"0.weight", "0.bias", "2.weight", "2.bias"}));
  Var x(random_tensor({2, 5, 2}, 51));
  expect_close(seq(x).value(), lin->forward(elu(conv->forward(x))).value().to_vector());
  EXPECT_EQ(&seq[1], seq.named_children()[1].second);
  EXPECT_NE(error_of([&] { seq[3]; }).find("out of range"), std::string::npos);
  // Modes propagate to the children.
  seq.eval();
  EXPECT_FALSE(seq[0].is_training());
}

}  // namespace
}  // namespace mograd
