// conv1d and its two adjoints. With y = conv(x, w):
//   <G, conv_input_grad(gy, w)>  = <conv(G, w), gy>          (linear in gy and in w)
//   <G, conv_weight_grad(x, gy)> = <conv(x, G), gy>          (linear in x and in gy)
// so each of the three ops differentiates into the other two, to any order.
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/conv1d.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"

namespace mograd {

namespace {

std::vector<Var> conv1d_inputs(const Var& x, const Var& w, const Var& bias) {
  std::vector<Var> inputs{x, w};
  if (bias.defined()) inputs.push_back(bias);
  return inputs;
}

// The gradients of conv1d's inputs (x, w[, bias]) from gy = dL/dy.
std::vector<Var> conv1d_grads(const GradContext& c, const Var& gy, const Conv1dGeometry& g) {
  const Var &x = c.inputs[0], &w = c.inputs[1];
  std::vector<Var> gs(c.inputs.size());
  if (c.needs_grad(0)) gs[0] = conv1d_input_grad(gy, w, x.shape()[1], g);
  if (c.needs_grad(1)) gs[1] = conv1d_weight_grad(x, gy, w.shape()[0], g);
  if (gs.size() == 3 && c.needs_grad(2)) gs[2] = sum(gy, {0, 1});
  return gs;
}

}  // namespace

Var conv1d(const Var& x, const Var& w, const Var& bias, const Conv1dGeometry& g) {
  Tensor y = conv1d_forward(x.value(), w.value(), bias.defined() ? bias.value() : Tensor(), g);
  return record("conv1d", std::move(y), conv1d_inputs(x, w, bias), [g](const GradContext& c) { return conv1d_grads(c, c.grad, g); });
}

Var conv1d_elu(const Var& x, const Var& w, const Var& bias, const Conv1dGeometry& g, double alpha) {
  if (!(alpha > 0)) fail("[conv1d_elu] alpha must be positive (the backward reads the sign of the input from the output), got {}", alpha);
  Tensor y = conv1d_elu_forward(x.value(), w.value(), bias.defined() ? bias.value() : Tensor(), g, alpha);
  return record("conv1d_elu", std::move(y), conv1d_inputs(x, w, bias), [g, alpha](const GradContext& c) {
    // elu' from the output alone: with alpha > 0, y > 0 exactly where the pre-activation is,
    // and below elu' = y + alpha. One fused pass when not recorded; Var ops when recorded,
    // so that the second derivative follows (as in elu's own backward).
    std::vector<Var> operands(c.inputs.begin(), c.inputs.end());
    operands.push_back(c.grad);
    const Tensor& y = c.output.value();
    Var gz = should_record(operands) ? where(gt_scalar(y, 0.0), c.grad, c.grad * (c.output + alpha))
                                     : Var(elu_backward(y, y, c.grad.value(), alpha));
    return conv1d_grads(c, gz, g);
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
