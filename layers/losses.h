#pragma once
// Losses of the three thesis models. All return a scalar Var (mean reductions) and are
// differentiable to second order.
#include <functional>

#include "autograd/var.h"
#include "tensor/random.h"

namespace mograd {

Var mse_loss(const Var& prediction, const Var& target);
Var l1_loss(const Var& prediction, const Var& target);
// mean(weight ⊙ |prediction − target|); weight is a constant that broadcasts to the
// prediction. Ch. 6's L_feat is weighted_l1(G, X_gt, α_gt·(1 − M) + M).
Var weighted_l1_loss(const Var& prediction, const Var& target, const Tensor& weight);
// The mean of per-element `errors` over the elements where `mask` (broadcast to their
// shape, e.g. [B, T, 1] over [B, T, C]) is 1, 0 when none is: padding left out of a loss.
Var masked_mean(const Var& errors, const Tensor& mask);
// The mean of |prediction − target| over the elements where mask is 1 (0 when none is).
Var masked_l1_loss(const Var& prediction, const Var& target, const Tensor& mask);
// The mean of (prediction − target)² over the elements where mask is 1 (0 when none is).
Var masked_mse_loss(const Var& prediction, const Var& target, const Tensor& mask);

// U = t·real + (1 − t)·fake with t ~ U(0, 1) drawn once per sample (not per element: the
// penalty is meant to hold on the straight lines between pairs of sequences). [B, ...]
Var interpolate_samples(const Var& real, const Var& fake, Generator& gen);

// WGAN-GP: E_b[(||∇_U D(U)_b ⊙ M_b||₂ − 1)²], the norm over each sample's frames and
// channels, the gradient taken with create_graph so that the penalty's own gradient reaches
// the critic's weights. `mask` broadcasts to U (e.g. [B, T, 1] for whole frames) or is
// undefined for no mask. `critic` maps U [B, ...] to scores [B] or [B, 1].
Var gradient_penalty(const std::function<Var(const Var&)>& critic, const Var& u, const Tensor& mask = Tensor());

}  // namespace mograd
