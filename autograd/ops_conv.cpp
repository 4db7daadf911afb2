// conv1d and its two adjoints. With y = conv(x, w):
//   <G, conv_input_grad(gy, w)>  = <conv(G, w), gy>          (linear in gy and in w)
//   <G, conv_weight_grad(x, gy)> = <conv(x, G), gy>          (linear in x and in gy)
// so each of the three ops differentiates into the other two, to any order.
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/conv1d.h"
#include "tensor/ops_reduce.h"

namespace mograd {

Var conv1d(const Var& x, const Var& w, const Var& bias, const Conv1dGeometry& g) {
  Tensor y = conv1d_forward(x.value(), w.value(), bias.defined() ? bias.value() : Tensor(), g);
  std::vector<Var> inputs{x, w};
  if (bias.defined()) inputs.push_back(bias);
  return record("conv1d", std::move(y), std::move(inputs), [g](const GradContext& c) {
    const Var &x = c.inputs[0], &w = c.inputs[1];
    std::vector<Var> gs(c.inputs.size());
    if (c.needs_grad(0)) gs[0] = conv1d_input_grad(c.grad, w, x.shape()[1], g);
    if (c.needs_grad(1)) gs[1] = conv1d_weight_grad(x, c.grad, w.shape()[0], g);
    if (gs.size() == 3 && c.needs_grad(2)) gs[2] = sum(c.grad, {0, 1});
    return gs;
  });
}

Var conv1d_input_grad(const Var& gy, const Var& w, std::int64_t length, const Conv1dGeometry& g) {
  return record("conv1d_input_grad", conv1d_input_grad(gy.value(), w.value(), length, g), {gy, w},
                [g](const GradContext& c) {
                  const Var &gy = c.inputs[0], &w = c.inputs[1];
                  return grads(c.needs_grad(0) ? conv1d(c.grad, w, Var(), g) : Var(),
                               c.needs_grad(1) ? conv1d_weight_grad(c.grad, gy, w.shape()[0], g) : Var());
                });
}

Var conv1d_weight_grad(const Var& x, const Var& gy, std::int64_t kernel, const Conv1dGeometry& g) {
  return record("conv1d_weight_grad", conv1d_weight_grad(x.value(), gy.value(), kernel, g), {x, gy},
                [g](const GradContext& c) {
                  const Var &x = c.inputs[0], &gy = c.inputs[1];
                  return grads(c.needs_grad(0) ? conv1d_input_grad(gy, c.grad, x.shape()[1], g) : Var(),
                               c.needs_grad(1) ? conv1d(x, c.grad, Var(), g) : Var());
                });
}

}  // namespace mograd
