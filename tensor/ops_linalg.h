#pragma once
// Matrix products on Eigen's GEMM, straight on the tensors' buffers (Eigen::Map; a
// transposed operand is a transposed map, never a transposed copy).
#include "tensor/tensor.h"

namespace mograd {

// op(a) · op(b) for rank-2 a, b, where op transposes when the flag is set.
// [M, K] · [K, N] -> [M, N]
Tensor matmul(const Tensor& a, const Tensor& b, bool transpose_a = false, bool transpose_b = false);

// Batched: [B, M, K] · [B, K, N] -> [B, M, N], with the same transpose flags per matrix.
Tensor bmm(const Tensor& a, const Tensor& b, bool transpose_a = false, bool transpose_b = false);

// out = beta * out + op(a) · op(b), into an existing [M, N] tensor (no allocation).
void matmul_into(Tensor& out, const Tensor& a, const Tensor& b, bool transpose_a, bool transpose_b, double beta);

}  // namespace mograd
