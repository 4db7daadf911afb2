#pragma once
// Elementwise kernels. Binary ops broadcast size-1 (and missing leading) dimensions the
// numpy way; both operands must have the same dtype. Masks (comparisons, in_range) are
// 0/1 tensors of the operand's dtype, so they multiply straight into gradients.
#include <utility>

#include "tensor/tensor.h"

namespace mograd {

// Unary
Tensor neg(const Tensor& x);
Tensor exp(const Tensor& x);
Tensor log(const Tensor& x);
Tensor sqrt(const Tensor& x);
Tensor abs(const Tensor& x);
Tensor sign(const Tensor& x);  // -1, 0 or 1
Tensor sigmoid(const Tensor& x);
Tensor tanh(const Tensor& x);
Tensor relu(const Tensor& x);
Tensor square(const Tensor& x);
Tensor leaky_relu(const Tensor& x, double slope);
Tensor elu(const Tensor& x, double alpha);
// out[i] = elu(in[i]) for n values on this thread (in == out is fine): elu's own kernel,
// for fused kernels that apply it to a block they have just written (float, double).
template <class T> void elu_values(const T* in, T* out, std::int64_t n, double alpha);
Tensor pow(const Tensor& x, double p);
Tensor clamp(const Tensor& x, double lo, double hi);
Tensor add_scalar(const Tensor& x, double s);
Tensor mul_scalar(const Tensor& x, double s);
Tensor gt_scalar(const Tensor& x, double s);               // x > s
Tensor in_range(const Tensor& x, double lo, double hi);    // lo <= x <= hi
// where(x > 0, 1, slope): the slope of leaky_relu, as a tensor
Tensor positive_or(const Tensor& x, double otherwise);

// Binary, broadcasting
Tensor add(const Tensor& a, const Tensor& b);
Tensor sub(const Tensor& a, const Tensor& b);
Tensor mul(const Tensor& a, const Tensor& b);
Tensor div(const Tensor& a, const Tensor& b);
Tensor pow(const Tensor& a, const Tensor& b);
Tensor maximum(const Tensor& a, const Tensor& b);
Tensor minimum(const Tensor& a, const Tensor& b);
Tensor greater(const Tensor& a, const Tensor& b);  // a > b
Tensor equal(const Tensor& a, const Tensor& b);    // a == b

// cond ? a : b, all three of one shape; cond is nonzero for true.
Tensor where(const Tensor& cond, const Tensor& a, const Tensor& b);
// dL/dx of y = elu(x, alpha) given g = dL/dy, in one pass: g where x > 0, else
// g·(y + alpha) (= g·alpha·eˣ). All three of one shape.
Tensor elu_backward(const Tensor& x, const Tensor& y, const Tensor& g, double alpha);
// x broadcast (copied) to `shape`.
Tensor broadcast_to(const Tensor& x, const Shape& shape);

// In place, on the tensor's own buffer (and so on every tensor sharing it).
void fill_(Tensor& x, double value);
void scale_(Tensor& x, double s);
void add_(Tensor& x, const Tensor& y);                   // x += y (y broadcast to x)
void axpy_(Tensor& x, double alpha, const Tensor& y);    // x += alpha * y, same shape

bool all_finite(const Tensor& x);
// The flat index of the first NaN or Inf of x and its value, or {-1, 0} when all are finite
// (for errors that say where: all_finite is the fast check).
std::pair<std::int64_t, double> first_non_finite(const Tensor& x);
// max |a - b| over all elements (same shape)
double max_abs_diff(const Tensor& a, const Tensor& b);

}  // namespace mograd
