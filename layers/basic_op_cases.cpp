// Gradient checks of Linear and the losses.
#include "autograd/ops.h"
#include "layers/linear.h"
#include "layers/losses.h"
#include "layers/op_cases.h"
#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

using namespace op_case;

// A frame mask [B, T, 1]: which frames of each sample count.
Tensor frame_mask() { return Tensor::from({1, 0, 1, 1, 1, 0}, {2, 3, 1}, f64); }

}  // namespace

std::vector<OpCase> basic_layer_op_cases() {
  std::vector<OpCase> t;
  t.push_back({"linear", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4}), normal(g, {4, 2}), normal(g, {2})}; },
               [](Args a) { return linear(a[0], a[1], a[2]); }});
  t.push_back({"mse_loss", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {2, 3})}; },
               [](Args a) { return mse_loss(a[0], a[1]); }});
  // Prediction and target 0.5 apart at least: |p − t| has no kink nearby.
  auto apart = [](Generator& g) {
    Tensor p = normal(g, {2, 3, 2});
    return Inputs{p, add(p, mul_scalar(add_scalar(mul_scalar(rand_bernoulli({2, 3, 2}, 0.5, g, f64), 2.0), -1.0), 0.7))};
  };
  t.push_back({"l1_loss", 2, apart, [](Args a) { return l1_loss(a[0], a[1]); }});
  t.push_back({"weighted_l1_loss", 2, apart, [](Args a) {
                 Tensor w = add_scalar(mul_scalar(frame_mask(), -9.0), 10.0);  // α_gt (1 − M) + M with α_gt = 10
                 return weighted_l1_loss(a[0], a[1], w);
               }});
  t.push_back({"masked_l1_loss", 2, apart, [](Args a) { return masked_l1_loss(a[0], a[1], frame_mask()); }});
  t.push_back({"masked_mse_loss", 2, apart, [](Args a) { return masked_mse_loss(a[0], a[1], frame_mask()); }});
  // The penalty of a critic tanh(U·w)·v summed over frames: its gradient with respect to the
  // critic's weights is a second-order gradient of the critic.
  t.push_back({"gradient_penalty", 1, [](Generator& g) { return Inputs{normal(g, {2, 3, 2}), normal(g, {2, 4}), normal(g, {4, 1})}; },
               [](Args a) {
                 auto critic = [&](const Var& u) { return sum(matmul(tanh(matmul(u, a[1])), a[2]), {1, 2}); };
                 return gradient_penalty(critic, a[0], frame_mask());
               },
               "its function is itself a gradient (dD/dU), so order 1 checks the critic's second-order gradient as "
               "the GAN takes it; order 2 would be a third derivative, which no training takes"});
  return t;
}

}  // namespace mograd
