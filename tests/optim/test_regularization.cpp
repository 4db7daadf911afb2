// l2_penalty and clip_grad_norm against hand computations.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "optim/regularization.h"
#include "tensor/parallel.h"
#include "tensor/random.h"
#include "tests/optim/optim_test_util.h"

namespace mograd {
namespace {

using test::bit_equal;
using test::param;
using test::set_grad;

TEST(L2Penalty, SumsSquaresAndDifferentiates) {
  Var w = param({1, 2, 3, 4}, {2, 2}), b = param({0.5, -1}, {2});
  Var all = l2_penalty(std::vector<Var>{w, b});
  EXPECT_EQ(all.rank(), 0);
  EXPECT_DOUBLE_EQ(all.item(), 1 + 4 + 9 + 16 + 0.25 + 1);  // 31.25
  backward(all);
  EXPECT_EQ(w.grad().value().to_vector(), (std::vector<double>{2, 4, 6, 8}));
  EXPECT_EQ(b.grad().value().to_vector(), (std::vector<double>{1, -2}));
}

TEST(L2Penalty, WeightsOnlyLeavesBiasesOut) {
  Var w = param({1, 2, 3, 4}, {2, 2}), b = param({0.5, -1}, {2}), k = param({1, 1}, {2, 1, 1});
  NamedParameters ps = {{"fc.w", w}, {"fc.b", b}, {"conv.k", k}};
  EXPECT_DOUBLE_EQ(l2_penalty(ps, weights_only).item(), 30 + 2);
  EXPECT_DOUBLE_EQ(l2_penalty(ps).item(), 30 + 1.25 + 2);
  EXPECT_EQ(filter_parameters(ps, weights_only).size(), 2u);
  auto only_fc = [](const std::string& name, const Var&) { return name.starts_with("fc."); };
  EXPECT_DOUBLE_EQ(l2_penalty(ps, only_fc).item(), 31.25);
  EXPECT_EQ(l2_penalty(std::vector<Var>{}).item(), 0.0);
}

TEST(L2Penalty, BetaTimesPenaltyInALoss) {
  // The ch. 5 form: loss = MSE + β·L2(weights), β = 1; its gradient is ∇MSE + 2β·w.
  Var w = param({0.5, -0.25}, {2, 1});
  Var x(Tensor::from({1, 2}, {1, 2}, Dtype::f64)), y(Tensor::from({1}, {1, 1}, Dtype::f64));
  const double beta = 1.0;
  Var loss = mean(square(matmul(x, w) - y)) + beta * l2_penalty(NamedParameters{{"w", w}}, weights_only);
  backward(loss);
  // x·w − y = 0.5 − 0.5 − 1 = −1: ∇MSE = 2·(−1)·xᵀ = (−2, −4); + 2·w = (1, −0.5)
  EXPECT_EQ(w.grad().value().to_vector(), (std::vector<double>{-1.0, -4.5}));
}

TEST(L2Penalty, RejectsMixedDtypes) {
  Var a = param({1}, {1}, Dtype::f32), b = param({1}, {1}, Dtype::f64);
  test::expect_error([&] { l2_penalty(std::vector<Var>{a, b}); }, {"[l2_penalty]", "float64", "float32"});
}

TEST(ClipGradNorm, ScalesEveryGradientByMaxOverTotal) {
  Var a = param({0, 0}, {2}), b = param({0}, {1}), none = param({7}, {1});
  set_grad(a, {3, 4});
  set_grad(b, {12});
  // total = √(3² + 4² + 12²) = √169 = 13; coef = 6.5 / (13 + 1e-6)
  const double total = clip_grad_norm(std::vector<Var>{a, b, none}, 6.5);
  EXPECT_EQ(total, 13.0);
  const double coef = 6.5 / (13.0 + 1e-6);
  EXPECT_EQ(a.grad().value().to_vector(), (std::vector<double>{3 * coef, 4 * coef}));
  EXPECT_EQ(b.grad().value().to_vector(), (std::vector<double>{12 * coef}));
  EXPECT_FALSE(none.grad().defined());
  EXPECT_NEAR(grad_norm({a, b}), 6.5, 1e-6);
}

TEST(ClipGradNorm, LeavesSmallGradientsAlone) {
  Var a = param({0, 0}, {2}, Dtype::f32);
  set_grad(a, {3, 4});
  const Tensor before = a.grad().value();
  EXPECT_EQ(clip_grad_norm(NamedParameters{{"a", a}}, 5.5), 5.0);
  EXPECT_TRUE(a.grad().value().shares_storage(before));
  EXPECT_EQ(a.grad().value().to_vector(), (std::vector<double>{3, 4}));
  // At max_norm = total exactly, PyTorch's coef = 5 / (5 + 1e-6) < 1 still scales.
  clip_grad_norm(NamedParameters{{"a", a}}, 5.0);
  EXPECT_NEAR(a.grad().value().at({1}), 4 * 5 / (5 + 1e-6), 1e-6);
}

TEST(ClipGradNorm, TotalIsInFloat64) {
  // (4·2⁶⁶)² = 2¹³⁶ overflows float32 (max ≈ 2¹²⁸), not float64.
  Var a = param({0, 0}, {2}, Dtype::f32);
  set_grad(a, {std::ldexp(3.0, 66), std::ldexp(4.0, 66)});
  EXPECT_EQ(clip_grad_norm(std::vector<Var>{a}, 1.0), std::ldexp(5.0, 66));
  EXPECT_NEAR(a.grad().value().at({0}), 0.6, 1e-6);
}

TEST(ClipGradNorm, GradientsSharingStorageAreScaledOnce) {
  // d/da and d/db of sum(a + b) may be one buffer after backward().
  Var a = param({1, 2}, {2}), b = param({3, 4}, {2});
  backward(sum(a + b));
  const double total = clip_grad_norm(std::vector<Var>{a, b}, 1.0);
  EXPECT_DOUBLE_EQ(total, 2.0);
  const double coef = 1.0 / (2.0 + 1e-6);
  EXPECT_EQ(a.grad().value().to_vector(), (std::vector<double>{coef, coef}));
  EXPECT_EQ(b.grad().value().to_vector(), (std::vector<double>{coef, coef}));
}

TEST(ClipGradNorm, NonFiniteTotal) {
  Var a = param({0, 0}, {2});
  set_grad(a, {INFINITY, 1});
  test::expect_error([&] { clip_grad_norm(std::vector<Var>{a}, 1.0, true); }, {"[clip_grad_norm]", "inf"});
  EXPECT_TRUE(std::isinf(clip_grad_norm(std::vector<Var>{a}, 1.0)));
}

TEST(ClipGradNorm, SameBitsAtAnyThreadCount) {
  const int saved = num_threads();
  Generator gen(3);
  Var a(rand_normal({5 * kParallelGrain + 17}, 0.0, 1.0, gen), true), b(rand_normal({100}, 0.0, 1.0, gen), true);
  const Tensor ga = rand_normal(a.shape(), 0.0, 1.0, gen), gb = rand_normal(b.shape(), 0.0, 1.0, gen);
  std::vector<double> totals;
  std::vector<Tensor> clipped;
  for (int threads : {1, 2, 3, 4}) {
    set_num_threads(threads);
    set_grad(a, ga);
    set_grad(b, gb);
    totals.push_back(clip_grad_norm(std::vector<Var>{a, b}, 1.0));
    clipped.push_back(a.grad().value());
  }
  set_num_threads(saved);
  // Against a plain sequential float64 sum.
  double ref = 0;
  for (const Tensor* g : {&ga, &gb})
    for (double v : g->to_vector()) ref += v * v;
  EXPECT_NEAR(totals[0], std::sqrt(ref), 1e-9 * std::sqrt(ref));
  for (std::size_t i = 1; i < totals.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(totals[i]), std::bit_cast<std::uint64_t>(totals[0]));
    EXPECT_TRUE(bit_equal(clipped[i], clipped[0]));
  }
}

}  // namespace
}  // namespace mograd
