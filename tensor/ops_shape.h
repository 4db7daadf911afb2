#pragma once
// Layout kernels: every result is a new contiguous tensor (reshape and narrow_rows, the
// zero-copy views, are members of Tensor).
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

// out.shape[i] = x.shape[perm[i]]
Tensor permute(const Tensor& x, const std::vector<int>& perm);
Tensor transpose(const Tensor& x, int axis_a, int axis_b);
Tensor concat(const std::vector<Tensor>& parts, int axis);
// Elements [start, stop) along `axis`.
Tensor slice(const Tensor& x, int axis, std::int64_t start, std::int64_t stop);
// `before` and `after` copies of `value` added on both sides of `axis`: the adjoint of slice.
Tensor pad(const Tensor& x, int axis, std::int64_t before, std::int64_t after, double value = 0.0);
// Rows indices[i] of `axis`, in that order (repeats allowed).
Tensor index_select(const Tensor& x, int axis, const std::vector<std::int64_t>& indices);
// zeros(shape) with src's slices added at indices along axis: the adjoint of index_select.
Tensor index_add(const Shape& shape, int axis, const std::vector<std::int64_t>& indices, const Tensor& src);

// The permutation that swaps axes a and b (negative axes allowed) of a tensor of `shape`.
std::vector<int> transposition(const Shape& shape, int a, int b);
// The inverse of a permutation.
std::vector<int> inverse_permutation(const std::vector<int>& perm);

}  // namespace mograd
