// The WGAN-GP penalty differentiates a gradient: (||∇_u D(u)|| − 1)², with D a tiny critic
// (conv1d stride 2 -> leaky_relu -> linear). Its gradient with respect to the critic's
// weights goes through the backward of conv1d, leaky_relu and matmul, and must match
// finite differences.
#include <gtest/gtest.h>

#include "autograd/engine.h"
#include "autograd/gradcheck.h"
#include "autograd/ops.h"

namespace mograd {
namespace {

constexpr std::int64_t B = 2, T = 8, C = 3, K = 3, H = 4;

Var critic(const Var& u, const Var& conv_w, const Var& conv_b, const Var& lin_w, const Var& lin_b) {
  Var h = leaky_relu(conv1d(u, conv_w, conv_b, {.stride = 2, .padding = 1, .dilation = 1}), 0.2);  // [B, 4, H]
  return matmul(reshape(h, {B, -1}), lin_w) + lin_b;                                                 // [B, 1]
}

// Mean over the batch of (||∇_u D(u)||₂ − 1)², the norm taken per sample over all of
// that sample's frames and channels.
Var gradient_penalty(const Tensor& u_value, const std::vector<Var>& w) {
  Var u(u_value, true);
  Var d = critic(u, w[0], w[1], w[2], w[3]);
  Var g = grad({sum(d)}, {u}, {}, {.create_graph = true})[0];
  Var norm = sqrt(sum(square(g), {1, 2}) + 1e-12);
  return mean(square(norm - 1.0));
}

std::vector<Tensor> critic_weights(Generator& gen) {
  return {rand_normal({K, C, H}, 0, 0.5, gen, Dtype::f64), rand_normal({H}, 0, 0.1, gen, Dtype::f64),
          rand_normal({2 * H * 2, 1}, 0, 0.5, gen, Dtype::f64), rand_normal({1}, 0, 0.1, gen, Dtype::f64)};
}

TEST(WganGp, PenaltyGradientMatchesFiniteDifferences) {
  Generator gen(11);
  Tensor u = rand_normal({B, T, C}, 0, 1, gen, Dtype::f64);
  std::vector<Tensor> weights = critic_weights(gen);
  GradcheckResult r = gradcheck([&](const std::vector<Var>& w) { return gradient_penalty(u, w); }, weights);
  EXPECT_TRUE(r.pass) << r.detail;
  EXPECT_LT(r.max_abs_err, 1e-6);
}

TEST(WganGp, PenaltyReachesTheCriticWeights) {
  Generator gen(12);
  Tensor u = rand_normal({B, T, C}, 0, 1, gen, Dtype::f64);
  std::vector<Var> w;
  for (Tensor& t : critic_weights(gen)) w.emplace_back(t, true);
  backward(gradient_penalty(u, w));
  // The conv and linear weights shape ∇_u D, so the penalty must move them.
  for (int i : {0, 2}) {
    ASSERT_TRUE(w[i].grad().defined()) << "weight " << i;
    double norm = 0;
    for (double v : w[i].grad().value().to_vector()) norm += v * v;
    EXPECT_GT(norm, 1e-8) << "weight " << i;
  }
}

}  // namespace
}  // namespace mograd
