// Losses against hand computations.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/losses.h"

namespace mograd {
namespace {

constexpr Dtype f64 = Dtype::f64;

TEST(Losses, MseAndL1) {
  Var p(Tensor::from({1, 2, 3, 4}, {2, 2}, f64)), t(Tensor::from({0, 2, 5, 3}, {2, 2}, f64));
  EXPECT_DOUBLE_EQ(mse_loss(p, t).item(), (1 + 0 + 4 + 1) / 4.0);
  EXPECT_DOUBLE_EQ(l1_loss(p, t).item(), (1 + 0 + 2 + 1) / 4.0);
}

TEST(Losses, WeightedAndMaskedL1) {
  // [B=1, T=3, C=2]; frames 0 and 2 are masked.
  Var p(Tensor::from({1, 1, 2, 2, 3, 3}, {1, 3, 2}, f64)), t(Tensor::zeros({1, 3, 2}, f64));
  Tensor mask = Tensor::from({1, 0, 1}, {1, 3, 1}, f64);
  EXPECT_DOUBLE_EQ(masked_l1_loss(p, t, mask).item(), (1 + 1 + 3 + 3) / 4.0);
  Tensor w = Tensor::from({10, 1, 10}, {1, 3, 1}, f64);
  EXPECT_DOUBLE_EQ(weighted_l1_loss(p, t, w).item(), (10 * 2 + 1 * 4 + 10 * 6) / 6.0);
  EXPECT_DOUBLE_EQ(masked_l1_loss(p, t, Tensor::zeros({1, 3, 1}, f64)).item(), 0.0);
}

TEST(Losses, InterpolationDrawsOneWeightPerSample) {
  Generator g(5);
  Var real(Tensor::ones({3, 4, 2}, f64)), fake(Tensor::zeros({3, 4, 2}, f64));
  Tensor u = interpolate_samples(real, fake, g).value();  // = t per sample
  for (int b = 0; b < 3; ++b) {
    double t = u.at({b, 0, 0});
    EXPECT_GT(t, 0.0);
    EXPECT_LT(t, 1.0);
    for (int i = 0; i < 4; ++i)
      for (int c = 0; c < 2; ++c) EXPECT_EQ(u.at({b, i, c}), t);
  }
  EXPECT_NE(u.at({0, 0, 0}), u.at({1, 0, 0}));
}

TEST(Losses, GradientPenaltyOfALinearCriticIsClosedForm) {
  // D(U)_b = Σ_{t,c} a[t,c] U[b,t,c]: ∇_U D = a for every sample, so the penalty is
  // (||a ⊙ M_b|| − 1)² averaged over b.
  Tensor a = Tensor::from({0.5, -1.0, 2.0, 0.25, 1.5, -0.5}, {1, 3, 2}, f64);
  Tensor mask = Tensor::from({1, 1, 0, 1, 0, 1}, {2, 3, 1}, f64);
  Generator g(1);
  Var u(rand_normal({2, 3, 2}, 0, 1, g, f64));
  auto critic = [&](const Var& x) { return sum(x * Var(a), {1, 2}); };
  double n0 = std::sqrt(0.25 + 1.0 + 4.0 + 0.0625), n1 = std::sqrt(0.25 + 1.0 + 2.25 + 0.25);
  double want = (std::pow(n0 - 1.0, 2) + std::pow(n1 - 1.0, 2)) / 2.0;
  EXPECT_NEAR(gradient_penalty(critic, u, mask).item(), want, 1e-9);
}

TEST(Losses, GradientPenaltyGradientReachesTheCritic) {
  Generator g(2);
  Var w(rand_normal({2, 3}, 0, 1, g, f64), true);
  Var u(rand_normal({2, 4, 2}, 0, 1, g, f64));
  auto critic = [&](const Var& x) { return sum(tanh(matmul(x, w)), {1, 2}); };
  backward(gradient_penalty(critic, u));
  ASSERT_TRUE(w.grad().defined());
  double norm = 0;
  for (double v : w.grad().value().to_vector()) norm += v * v;
  EXPECT_GT(norm, 1e-6);
}

}  // namespace
}  // namespace mograd
