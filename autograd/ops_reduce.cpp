// Reductions, broadcasting and their adjoints.
#include <algorithm>
#include <array>
#include <numeric>

#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

std::vector<int> all_axes(int rank) {
  std::vector<int> a(rank);
  std::iota(a.begin(), a.end(), 0);
  return a;
}

// g (the gradient of a reduction) back over the input's shape.
Var spread(const Var& g, const Shape& input, const std::vector<int>& axes) {
  return expand(reshape(g, reduced_shape(input, axes, true, "reduce")), input);
}

}  // namespace

Var sum(const Var& x, const std::vector<int>& axes, bool keepdim) {
  return record("sum", sum(x.value(), axes, keepdim), {x},
                [axes](const GradContext& c) { return grads(spread(c.grad, c.inputs[0].shape(), axes)); });
}

Var sum(const Var& x) { return sum(x, all_axes(x.rank())); }

Var mean(const Var& x, const std::vector<int>& axes, bool keepdim) {
  std::int64_t count = x.numel() / std::max<std::int64_t>(1, reduced_shape(x.shape(), axes, false, "mean").numel());
  double scale = 1.0 / static_cast<double>(std::max<std::int64_t>(count, 1));
  return record("mean", mean(x.value(), axes, keepdim), {x},
                [axes, scale](const GradContext& c) { return grads(spread(c.grad, c.inputs[0].shape(), axes) * scale); });
}

Var mean(const Var& x) { return mean(x, all_axes(x.rank())); }

Var max(const Var& x, const std::vector<int>& axes_in, bool keepdim) {
  std::vector<int> axes;
  for (int a : axes_in) axes.push_back(x.shape().axis(a, "max"));
  std::sort(axes.begin(), axes.end());
  axes.erase(std::unique(axes.begin(), axes.end()), axes.end());
  if (axes.size() > 1) {
    // Several axes: move them last, flatten them into one, reduce that.
    std::vector<int> perm;
    for (int i = 0; i < x.rank(); ++i)
      if (!std::binary_search(axes.begin(), axes.end(), i)) perm.push_back(i);
    perm.insert(perm.end(), axes.begin(), axes.end());
    Shape kept = reduced_shape(x.shape(), axes, false, "max");
    std::vector<std::int64_t> flat = kept.vec();
    flat.push_back(-1);
    Var m = max(reshape(permute(x, perm), flat), {-1}, false);
    return reshape(m, reduced_shape(x.shape(), axes, keepdim, "max"));
  }
  if (axes.empty()) return x;
  int axis = axes[0];
  return record("max", max(x.value(), {axis}, keepdim), {x}, [axis](const GradContext& c) {
    const Var& x = c.inputs[0];
    // One pass when not recorded (the composite made a broadcast copy, a mask and a product);
    // a recorded backward stays in Var ops, differentiable again.
    const std::array<Var, 2> operands{x, c.grad};
    if (!should_record(operands)) return grads(Var(max_backward(x.value(), c.grad.value(), axis)));
    return grads(spread(c.grad, x.shape(), {axis}) * Var(argmax_mask(x.value(), axis)));
  });
}

Var expand(const Var& x, const Shape& shape) {
  if (x.shape() == shape) return x;
  return record("expand", broadcast_to(x.value(), shape), {x},
                [](const GradContext& c) { return grads(sum_to(c.grad, c.inputs[0].shape())); });
}

Var sum_to(const Var& x, const Shape& shape) {
  if (x.shape() == shape) return x;
  return record("sum_to", sum_to(x.value(), shape), {x},
                [](const GradContext& c) { return grads(expand(c.grad, c.inputs[0].shape())); });
}

}  // namespace mograd
