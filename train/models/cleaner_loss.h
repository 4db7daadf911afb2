#pragma once
// The cleaner's training loss (THESIS.md eq. 4.6–4.9):
//   L = L_MSE + w_der · L_der + w_dis · L_dis
//   L_MSE = mean (X_gt − X̂)²                          over frames 1..T−1 (x̂[0] is the input)
//   L_der = Σ_k mean (X_gt^(k) − X̂^(k))²              forward derivatives, k = 1..K
//   L_dis = mean (D_gt − D̂)² + α_dis · mean (D_i − D̂)²  over the rig's 6 loss distances
// D = d(X) measured on the rig (train/face/distance_map.h: nonlinear once the rig has
// correctives or Euclidean distances), D̂ differentiable through the map, D_gt and D_i
// constants. Means are over every element (PyTorch's MSELoss).
#include <optional>

#include "autograd/var.h"
#include "tensor/tensor.h"
#include "train/face/distance_map.h"
#include "train/models/cleaner.h"

namespace mograd {

struct CleanerLossWeights {
  double der = 0.01, dis = 0.1, alpha_dis = 0.8;
};

struct CleanerLoss {
  Var total;
  double mse = 0, der = 0, dis = 0;  // the unweighted terms
};

// clean and noisy [T, B, M], dt [T, B, 1], time-major like Cleaner::forward;
// `loss_distances` the rig's loss distances over the M channels, or an empty map (no
// distances) to drop L_dis (a dataset without rig).
CleanerLoss cleaner_loss(const Cleaner::Output& out, const Tensor& clean, const Tensor& noisy, const Tensor& dt,
                         const DistanceMap& loss_distances, std::int64_t order, const CleanerLossWeights& weights);

}  // namespace mograd
