#include "train/models/cleaner_loss.h"

#include "autograd/ops.h"
#include "tensor/ops_shape.h"
#include "train/models/derivatives.h"

namespace mograd {

CleanerLoss cleaner_loss(const Cleaner::Output& out, const Tensor& clean, const Tensor& noisy, const Tensor& dt,
                         const DistanceMap& loss_distances, std::int64_t order, const CleanerLossWeights& w) {
  const std::int64_t T = clean.shape()[0], M = clean.shape()[2];
  const Var estimate = slice(out.estimate, 0, 1, T);
  const Var error = Var(slice(clean, 0, 1, T)) - estimate;
  CleanerLoss loss;
  Var total = mean(square(error));
  loss.mse = total.value().item();

  Tensor truth = clean;
  Var der;
  for (std::int64_t k = 1; k <= order && T - k >= 1; ++k) {
    truth = forward_difference(truth, slice(dt, 0, 0, T - k + 1));  // X_gt^(k), T − k frames
    const Var predicted = slice(slice(out.derivatives, 2, (k - 1) * M, k * M), 0, 0, T - k);
    const Var term = mean(square(predicted - Var(truth)));
    der = der.defined() ? der + term : term;
  }
  loss.der = der.value().item();
  total = total + w.der * der;

  if (loss_distances.num_distances() > 0) {
    const Var estimated = loss_distances(estimate);
    const Var truth_distances(loss_distances(slice(clean, 0, 1, T))), input_distances(loss_distances(slice(noisy, 0, 1, T)));
    const Var dis = mean(square(truth_distances - estimated)) + w.alpha_dis * mean(square(input_distances - estimated));
    loss.dis = dis.value().item();
    total = total + w.dis * dis;
  }
  loss.total = total;
  return loss;
}

}  // namespace mograd
