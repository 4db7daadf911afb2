#include "train/models/derivatives.h"

#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"

namespace mograd {

Tensor forward_difference(const Tensor& x, const Tensor& dt) {
  const std::int64_t T = x.shape()[0];
  if (T < 2) fail("[derivative] needs at least 2 frames, got {}", T);
  return div(sub(slice(x, 0, 1, T), slice(x, 0, 0, T - 1)), slice(dt, 0, 0, T - 1));
}

Tensor backward_difference(const Tensor& x, const Tensor& dt) { return pad(forward_difference(x, dt), 0, 1, 0); }

}  // namespace mograd
