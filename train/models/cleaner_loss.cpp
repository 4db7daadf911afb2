#include "train/models/cleaner_loss.h"

#include "autograd/ops.h"
#include "tensor/ops_shape.h"
#include "train/models/derivatives.h"

namespace mograd {
namespace {

// mean((x · A)²) for x [T, B, M] and A [M, D].
Var mean_square_distance(const Var& x, const Tensor& a) {
  const Shape& s = x.value().shape();
  return mean(square(matmul(reshape(x, {s[0] * s[1], s[2]}), Var(a))));
}

}  // namespace

CleanerLoss cleaner_loss(const Cleaner::Output& out, const Tensor& clean, const Tensor& noisy, const Tensor& dt,
                         const Tensor& distance_a, std::int64_t order, const CleanerLossWeights& w) {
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

  if (distance_a.defined()) {
    const Var to_input = Var(slice(noisy, 0, 1, T)) - estimate;
    const Var dis = mean_square_distance(error, distance_a) + w.alpha_dis * mean_square_distance(to_input, distance_a);
    loss.dis = dis.value().item();
    total = total + w.dis * dis;
  }
  loss.total = total;
  return loss;
}

}  // namespace mograd
