// Layout ops. Each backward is the adjoint layout op: reshape ↔ reshape, permute ↔ the
// inverse permutation, slice ↔ pad, concat ↔ slices, index_select ↔ index_add.
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_shape.h"

namespace mograd {

Var reshape(const Var& x, const Shape& shape) {
  if (x.shape() == shape) return x;
  return record("reshape", x.value().reshape(shape), {x},
                [](const GradContext& c) { return grads(reshape(c.grad, c.inputs[0].shape())); });
}

Var reshape(const Var& x, const std::vector<std::int64_t>& dims) {
  return reshape(x, x.value().reshape(std::span<const std::int64_t>(dims)).shape());
}

Var reshape(const Var& x, std::initializer_list<std::int64_t> dims) { return reshape(x, std::vector<std::int64_t>(dims)); }

Var permute(const Var& x, const std::vector<int>& perm) {
  return record("permute", permute(x.value(), perm), {x},
                [perm](const GradContext& c) { return grads(permute(c.grad, inverse_permutation(perm))); });
}

Var transpose(const Var& x, int a, int b) { return permute(x, transposition(x.shape(), a, b)); }

Var concat(const std::vector<Var>& parts, int axis_in) {
  std::vector<Tensor> values;
  values.reserve(parts.size());
  for (const Var& p : parts) values.push_back(p.value());
  Tensor out = concat(values, axis_in);
  int axis = out.shape().axis(axis_in, "concat");
  return record("concat", std::move(out), parts, [axis](const GradContext& c) {
    std::vector<Var> gs(c.inputs.size());
    std::int64_t at = 0;
    for (std::size_t i = 0; i < c.inputs.size(); ++i) {
      std::int64_t n = c.inputs[i].shape()[axis];
      if (c.needs_grad(i)) gs[i] = slice(c.grad, axis, at, at + n);
      at += n;
    }
    return gs;
  });
}

std::vector<Var> split(const Var& x, int axis, const std::vector<std::int64_t>& sizes) {
  int a = x.shape().axis(axis, "split");
  std::int64_t total = 0;
  for (std::int64_t s : sizes) total += s;
  if (total != x.shape()[a]) fail("[split] sizes add up to {}, axis {} of {} has {}", total, a, x.shape().str(), x.shape()[a]);
  std::vector<Var> out;
  std::int64_t at = 0;
  for (std::int64_t s : sizes) {
    out.push_back(slice(x, a, at, at + s));
    at += s;
  }
  return out;
}

Var slice(const Var& x, int axis_in, std::int64_t start, std::int64_t stop) {
  int axis = x.shape().axis(axis_in, "slice");
  std::int64_t n = x.shape()[axis];
  return record("slice", slice(x.value(), axis, start, stop), {x},
                [axis, start, stop, n](const GradContext& c) { return grads(pad(c.grad, axis, start, n - stop)); });
}

Var pad(const Var& x, int axis_in, std::int64_t before, std::int64_t after) {
  int axis = x.shape().axis(axis_in, "pad");
  std::int64_t n = x.shape()[axis];
  return record("pad", pad(x.value(), axis, before, after), {x},
                [axis, before, n](const GradContext& c) { return grads(slice(c.grad, axis, before, before + n)); });
}

Var index_select(const Var& x, int axis_in, const std::vector<std::int64_t>& indices) {
  int axis = x.shape().axis(axis_in, "index_select");
  return record("index_select", index_select(x.value(), axis, indices), {x}, [axis, indices](const GradContext& c) {
    return grads(index_add(c.inputs[0].shape(), axis, indices, c.grad));
  });
}

Var index_add(const Shape& shape, int axis_in, const std::vector<std::int64_t>& indices, const Var& src) {
  int axis = shape.axis(axis_in, "index_add");
  return record("index_add", index_add(shape, axis, indices, src.value()), {src},
                [axis, indices](const GradContext& c) { return grads(index_select(c.grad, axis, indices)); });
}

}  // namespace mograd
