// Elementwise ops and their derivatives.
#include <array>

#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"

namespace mograd {
namespace {

// Gradient of a broadcast operand: summed back to its own shape.
Var to_shape(const Var& g, const Var& operand) { return g.shape() == operand.shape() ? g : sum_to(g, operand.shape()); }

Var constant(const Tensor& t) { return Var(t); }

}  // namespace

Var add(const Var& a, const Var& b) {
  return record("add", add(a.value(), b.value()), {a, b}, [](const GradContext& c) {
    return grads(c.needs_grad(0) ? to_shape(c.grad, c.inputs[0]) : Var(), c.needs_grad(1) ? to_shape(c.grad, c.inputs[1]) : Var());
  });
}

Var sub(const Var& a, const Var& b) {
  return record("sub", sub(a.value(), b.value()), {a, b}, [](const GradContext& c) {
    return grads(c.needs_grad(0) ? to_shape(c.grad, c.inputs[0]) : Var(), c.needs_grad(1) ? to_shape(-c.grad, c.inputs[1]) : Var());
  });
}

Var mul(const Var& a, const Var& b) {
  return record("mul", mul(a.value(), b.value()), {a, b}, [](const GradContext& c) {
    const Var &a = c.inputs[0], &b = c.inputs[1];
    return grads(c.needs_grad(0) ? to_shape(c.grad * b, a) : Var(), c.needs_grad(1) ? to_shape(c.grad * a, b) : Var());
  });
}

Var div(const Var& a, const Var& b) {
  return record("div", div(a.value(), b.value()), {a, b}, [](const GradContext& c) {
    const Var &a = c.inputs[0], &b = c.inputs[1];
    // d(a/b)/db = -(a/b)/b, written with the output
    return grads(c.needs_grad(0) ? to_shape(c.grad / b, a) : Var(),
                 c.needs_grad(1) ? to_shape(-(c.grad * c.output) / b, b) : Var());
  });
}

Var pow(const Var& a, const Var& b) {
  return record("pow", pow(a.value(), b.value()), {a, b}, [](const GradContext& c) {
    const Var &a = c.inputs[0], &b = c.inputs[1];
    return grads(c.needs_grad(0) ? to_shape(c.grad * b * pow(a, b - 1.0), a) : Var(),
                 c.needs_grad(1) ? to_shape(c.grad * c.output * log(a), b) : Var());
  });
}

Var add(const Var& a, double s) {
  return record("add_scalar", add_scalar(a.value(), s), {a}, [](const GradContext& c) { return grads(c.grad); });
}

Var mul(const Var& a, double s) {
  return record("mul_scalar", mul_scalar(a.value(), s), {a}, [s](const GradContext& c) { return grads(c.grad * s); });
}

Var pow(const Var& x, double p) {
  return record("pow_scalar", pow(x.value(), p), {x}, [p](const GradContext& c) {
    if (p == 0.0) return grads(Var());
    if (p == 1.0) return grads(c.grad);
    return grads(c.grad * (p * pow(c.inputs[0], p - 1.0)));
  });
}

Var neg(const Var& x) {
  return record("neg", neg(x.value()), {x}, [](const GradContext& c) { return grads(-c.grad); });
}

Var exp(const Var& x) {
  return record("exp", exp(x.value()), {x}, [](const GradContext& c) { return grads(c.grad * c.output); });
}

Var log(const Var& x) {
  return record("log", log(x.value()), {x}, [](const GradContext& c) { return grads(c.grad / c.inputs[0]); });
}

Var sqrt(const Var& x) {
  return record("sqrt", sqrt(x.value()), {x}, [](const GradContext& c) { return grads((c.grad * 0.5) / c.output); });
}

Var abs(const Var& x) {
  return record("abs", abs(x.value()), {x},
                [](const GradContext& c) { return grads(c.grad * constant(sign(c.inputs[0].value()))); });
}

Var square(const Var& x) {
  return record("square", square(x.value()), {x}, [](const GradContext& c) { return grads(c.grad * (2.0 * c.inputs[0])); });
}

Var sigmoid(const Var& x) {
  return record("sigmoid", sigmoid(x.value()), {x},
                [](const GradContext& c) { return grads(c.grad * (c.output * (1.0 - c.output))); });
}

Var tanh(const Var& x) {
  return record("tanh", tanh(x.value()), {x},
                [](const GradContext& c) { return grads(c.grad * (1.0 - square(c.output))); });
}

Var relu(const Var& x) {
  return record("relu", relu(x.value()), {x},
                [](const GradContext& c) { return grads(c.grad * constant(gt_scalar(c.inputs[0].value(), 0.0))); });
}

Var leaky_relu(const Var& x, double slope) {
  return record("leaky_relu", leaky_relu(x.value(), slope), {x}, [slope](const GradContext& c) {
    return grads(c.grad * constant(positive_or(c.inputs[0].value(), slope)));
  });
}

Var elu(const Var& x, double alpha) {
  // For x <= 0, elu'(x) = alpha·exp(x) = output + alpha. A first-order backward is one fused
  // pass (the composite took six over memory, a fifth of a U-Net step); a recorded one is
  // written with Var ops on the output, so the second derivative follows.
  return record("elu", elu(x.value(), alpha), {x}, [alpha](const GradContext& c) {
    const std::array<Var, 2> operands{c.inputs[0], c.grad};
    if (!should_record(operands)) return grads(Var(elu_backward(c.inputs[0].value(), c.output.value(), c.grad.value(), alpha)));
    return grads(where(gt_scalar(c.inputs[0].value(), 0.0), c.grad, c.grad * (c.output + alpha)));
  });
}

Var clamp(const Var& x, double lo, double hi) {
  return record("clamp", clamp(x.value(), lo, hi), {x}, [lo, hi](const GradContext& c) {
    return grads(c.grad * constant(in_range(c.inputs[0].value(), lo, hi)));
  });
}

Var where(const Tensor& cond, const Var& a, const Var& b) {
  if (cond.dtype() != a.dtype()) fail("[where] condition is {}, values are {}", dtype_name(cond.dtype()), dtype_name(a.dtype()));
  Tensor mask = gt_scalar(abs(cond), 0.0);
  Var ea = a.shape() == cond.shape() ? a : expand(a, cond.shape());
  Var eb = b.shape() == cond.shape() ? b : expand(b, cond.shape());
  return record("where", where(mask, ea.value(), eb.value()), {ea, eb}, [mask](const GradContext& c) {
    return grads(c.needs_grad(0) ? where(mask, c.grad, Var(Tensor::zeros(mask.shape(), mask.dtype()))) : Var(),
                 c.needs_grad(1) ? where(mask, Var(Tensor::zeros(mask.shape(), mask.dtype())), c.grad) : Var());
  });
}

Var masked_fill(const Var& x, const Tensor& mask, double value) {
  return where(mask, Var(Tensor::full(x.shape(), value, x.dtype())), x);
}

Var operator+(const Var& a, const Var& b) { return add(a, b); }
Var operator-(const Var& a, const Var& b) { return sub(a, b); }
Var operator*(const Var& a, const Var& b) { return mul(a, b); }
Var operator/(const Var& a, const Var& b) { return div(a, b); }
Var operator-(const Var& x) { return neg(x); }
Var operator+(const Var& a, double s) { return add(a, s); }
Var operator+(double s, const Var& a) { return add(a, s); }
Var operator-(const Var& a, double s) { return add(a, -s); }
Var operator-(double s, const Var& a) { return add(neg(a), s); }
Var operator*(const Var& a, double s) { return mul(a, s); }
Var operator*(double s, const Var& a) { return mul(a, s); }
Var operator/(const Var& a, double s) { return mul(a, 1.0 / s); }
Var operator/(double s, const Var& a) { return mul(pow(a, -1.0), s); }

}  // namespace mograd
