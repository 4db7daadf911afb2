#pragma once
// SGD with momentum, PyTorch's torch.optim.SGD semantics. Per parameter, with g its
// gradient:
//   g   = g + weight_decay · p                       (L2, coupled into the gradient)
//   buf = g on the first update, else momentum · buf + (1 − dampening) · g
//   d   = nesterov ? g + momentum · buf : buf        (d = g when momentum is 0)
//   p   = p − lr · d
// State: "sgd.momentum_buffer.<param>" (only when momentum != 0).
#include "optim/optimizer.h"

namespace mograd {

struct SGDOptions {
  double lr = 1e-3;
  double momentum = 0.0;
  double dampening = 0.0;
  bool nesterov = false;  // needs momentum > 0 and dampening 0, as in PyTorch
  double weight_decay = 0.0;
};

class SGD : public Optimizer {
 public:
  explicit SGD(NamedParameters params, SGDOptions options = {});
  const SGDOptions& options() const { return options_; }

 protected:
  void update(Tensor& param, const Tensor& grad, std::span<Tensor> buffers, std::int64_t step) override;

 private:
  SGDOptions options_;
};

}  // namespace mograd
