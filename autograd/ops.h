#pragma once
// Differentiable ops on Vars. Every backward here is written with these same ops, so every
// op is differentiable to any order (the WGAN-GP penalty needs the second) unless noted.
// Broadcasting follows tensor/ops_elementwise.h; gradients are summed back to each
// operand's shape.
#include <vector>

#include "autograd/var.h"
#include "tensor/conv1d.h"

namespace mograd {

// --- elementwise -----------------------------------------------------------------------
Var add(const Var& a, const Var& b);
Var sub(const Var& a, const Var& b);
Var mul(const Var& a, const Var& b);
Var div(const Var& a, const Var& b);
Var pow(const Var& a, const Var& b);  // a > 0 where b's gradient is wanted
Var add(const Var& a, double s);
Var mul(const Var& a, double s);
Var pow(const Var& x, double p);
Var neg(const Var& x);
Var exp(const Var& x);
Var log(const Var& x);
Var sqrt(const Var& x);
Var abs(const Var& x);  // gradient sign(x), 0 at 0
Var square(const Var& x);
Var sigmoid(const Var& x);
Var tanh(const Var& x);
Var relu(const Var& x);
Var leaky_relu(const Var& x, double slope = 0.01);
Var elu(const Var& x, double alpha = 1.0);
// Gradient 1 inside [lo, hi], 0 outside.
Var clamp(const Var& x, double lo, double hi);
// cond ? a : b elementwise; cond is a constant 0/1 tensor, a and b broadcast to its shape.
Var where(const Tensor& cond, const Var& a, const Var& b);
// x where mask is 0, `value` where it is 1.
Var masked_fill(const Var& x, const Tensor& mask, double value);

Var operator+(const Var& a, const Var& b);
Var operator-(const Var& a, const Var& b);
Var operator*(const Var& a, const Var& b);
Var operator/(const Var& a, const Var& b);
Var operator-(const Var& x);
Var operator+(const Var& a, double s);
Var operator+(double s, const Var& a);
Var operator-(const Var& a, double s);
Var operator-(double s, const Var& a);
Var operator*(const Var& a, double s);
Var operator*(double s, const Var& a);
Var operator/(const Var& a, double s);
Var operator/(double s, const Var& a);

// --- reductions ------------------------------------------------------------------------
Var sum(const Var& x);  // all elements, rank 0
Var sum(const Var& x, const std::vector<int>& axes, bool keepdim = false);
Var mean(const Var& x);
Var mean(const Var& x, const std::vector<int>& axes, bool keepdim = false);
// Gradient flows to the first maximum along each reduced line.
Var max(const Var& x, const std::vector<int>& axes, bool keepdim = false);
// Broadcast copy to `shape`, and its adjoint.
Var expand(const Var& x, const Shape& shape);
Var sum_to(const Var& x, const Shape& shape);

// --- linear algebra --------------------------------------------------------------------
// [..., M, K] · [K, N] -> [..., M, N] (leading dims folded into M), or batched
// [B, M, K] · [B, K, N] -> [B, M, N].
Var matmul(const Var& a, const Var& b);
// op(a) · op(b) on matrices (or batches of them), op transposing when its flag is set.
Var mm(const Var& a, const Var& b, bool transpose_a, bool transpose_b);

// --- layout ----------------------------------------------------------------------------
Var reshape(const Var& x, const Shape& shape);
Var reshape(const Var& x, const std::vector<std::int64_t>& dims);  // one dim may be -1
Var reshape(const Var& x, std::initializer_list<std::int64_t> dims);
Var permute(const Var& x, const std::vector<int>& perm);
Var transpose(const Var& x, int axis_a, int axis_b);
Var concat(const std::vector<Var>& parts, int axis);
std::vector<Var> split(const Var& x, int axis, const std::vector<std::int64_t>& sizes);
Var slice(const Var& x, int axis, std::int64_t start, std::int64_t stop);
Var pad(const Var& x, int axis, std::int64_t before, std::int64_t after);  // zeros
Var index_select(const Var& x, int axis, const std::vector<std::int64_t>& indices);
Var index_add(const Shape& shape, int axis, const std::vector<std::int64_t>& indices, const Var& src);

// --- convolution -----------------------------------------------------------------------
// x [B, T, Cin], weight [K, Cin, Cout], bias [Cout] or undefined -> [B, Tout, Cout]
// (tensor/conv1d.h). Its backward is built from conv1d_input_grad and conv1d_weight_grad,
// which are differentiable too: the three are each other's adjoints.
Var conv1d(const Var& x, const Var& weight, const Var& bias, const Conv1dGeometry& geometry = {});
// elu(conv1d(x, weight, bias), alpha) as one node (alpha > 0): the activation applied in the
// convolution's epilogue; differentiable to any order like the two ops it fuses.
Var conv1d_elu(const Var& x, const Var& weight, const Var& bias, const Conv1dGeometry& geometry, double alpha);
Var conv1d_input_grad(const Var& grad_y, const Var& weight, std::int64_t length, const Conv1dGeometry& geometry);
Var conv1d_weight_grad(const Var& x, const Var& grad_y, std::int64_t kernel, const Conv1dGeometry& geometry);

}  // namespace mograd
