#include "layers/losses.h"

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "tensor/ops_reduce.h"

namespace mograd {

Var mse_loss(const Var& prediction, const Var& target) { return mean(square(prediction - target)); }

Var l1_loss(const Var& prediction, const Var& target) { return mean(abs(prediction - target)); }

Var weighted_l1_loss(const Var& prediction, const Var& target, const Tensor& weight) {
  Var w(weight);
  return mean(expand(w, prediction.shape()) * abs(prediction - target));
}

Var masked_mean(const Var& errors, const Tensor& mask) {
  double count = sum_all(mask).item() * static_cast<double>(errors.numel()) / static_cast<double>(mask.numel());
  Var masked = expand(Var(mask), errors.shape()) * errors;
  return count > 0 ? sum(masked) / count : sum(masked) * 0.0;
}

Var masked_l1_loss(const Var& prediction, const Var& target, const Tensor& mask) {
  return masked_mean(abs(prediction - target), mask);
}

Var masked_mse_loss(const Var& prediction, const Var& target, const Tensor& mask) {
  return masked_mean(square(prediction - target), mask);
}

Var interpolate_samples(const Var& real, const Var& fake, Generator& gen) {
  if (!(real.shape() == fake.shape()))
    fail("[interpolate_samples] real {} and fake {} differ in shape", real.shape().str(), fake.shape().str());
  Shape per_sample{real.shape()[0]};
  for (int i = 1; i < real.rank(); ++i) per_sample.push_back(1);
  Var t(rand_uniform(per_sample, 0.0, 1.0, gen, real.dtype()));
  return t * real + (1.0 - t) * fake;
}

Var gradient_penalty(const std::function<Var(const Var&)>& critic, const Var& u_in, const Tensor& mask) {
  // The penalty differentiates with respect to U itself: make it a leaf of its own when it
  // is not one already (a detached interpolation), so the gradient below is ∂D/∂U.
  Var u = u_in.requires_grad() ? u_in : Var(u_in.value(), true);
  Var scores = critic(u);
  Var g = grad({sum(scores)}, {u}, {}, {.create_graph = true})[0];
  if (mask.defined()) g = g * expand(Var(mask), g.shape());
  std::vector<int> per_sample_axes;
  for (int i = 1; i < g.rank(); ++i) per_sample_axes.push_back(i);
  // The tiny epsilon keeps sqrt differentiable where a masked gradient is exactly zero.
  Var norm = sqrt(sum(square(g), per_sample_axes) + 1e-12);
  return mean(square(norm - 1.0));
}

}  // namespace mograd
