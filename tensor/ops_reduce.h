#pragma once
// Reductions. `axes` may be negative and in any order; an empty list reduces nothing.
// Summation order is fixed by the shape alone (never by the thread count), so results are
// bit-identical at any MOGRAD_THREADS.
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

Tensor sum(const Tensor& x, std::vector<int> axes, bool keepdim = false);
Tensor mean(const Tensor& x, std::vector<int> axes, bool keepdim = false);
Tensor max(const Tensor& x, std::vector<int> axes, bool keepdim = false);
Tensor sum_all(const Tensor& x);   // rank 0
Tensor mean_all(const Tensor& x);  // rank 0

// 1 at the first maximum along `axis`, 0 elsewhere (shape of x): where max's gradient goes.
Tensor argmax_mask(const Tensor& x, int axis);
// max's gradient in one pass, spread(g)·argmax_mask(x): g (x's shape without `axis`, or
// with it kept as 1) at the first maximum along `axis`, 0 elsewhere; x's shape.
Tensor max_backward(const Tensor& x, const Tensor& g, int axis);

// Sums x down to `shape`, which x's shape broadcasts from: the adjoint of broadcast_to.
Tensor sum_to(const Tensor& x, const Shape& shape);

// The shape left after reducing `axes` (kept as size 1 when keepdim).
Shape reduced_shape(const Shape& s, const std::vector<int>& axes, bool keepdim, const char* op);

}  // namespace mograd
