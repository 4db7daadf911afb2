#pragma once
// 1-D convolution in mograd's sequence layout (channels last, no transposes needed):
//   x [B, T, Cin], weight [K, Cin, Cout], bias [Cout] (optional) -> y [B, Tout, Cout]
//   y[b, t, o] = bias[o] + Σ_k Σ_c x_pad[b, t·stride + k·dilation, c] · weight[k, c, o]
//   Tout = (T + 2·padding − dilation·(K − 1) − 1) / stride + 1
// With channels last, the K·Cin inputs of one output frame are K runs of Cin contiguous
// values (one run of K·Cin when dilation is 1), so the forward pass is a GEMM on a strided
// map of the input with no im2col copy.
//
// The three kernels are each other's adjoints, which is what makes conv1d differentiable
// to any order (see autograd/ops_conv.cpp).
#include "tensor/tensor.h"

namespace mograd {

struct Conv1dGeometry {
  std::int64_t stride = 1, padding = 0, dilation = 1;
};

std::int64_t conv1d_output_length(std::int64_t length, std::int64_t kernel, const Conv1dGeometry& g);

// y = conv1d(x, w) + bias; pass an undefined tensor for no bias.
Tensor conv1d_forward(const Tensor& x, const Tensor& weight, const Tensor& bias, const Conv1dGeometry& g);
// elu(conv1d_forward(x, weight, bias), alpha), the activation applied to each block of
// output frames as soon as it is complete (one pass over y fewer).
Tensor conv1d_elu_forward(const Tensor& x, const Tensor& weight, const Tensor& bias, const Conv1dGeometry& g, double alpha);
// dL/dx from dL/dy: [B, Tout, Cout] -> [B, length, Cin]
Tensor conv1d_input_grad(const Tensor& grad_y, const Tensor& weight, std::int64_t length, const Conv1dGeometry& g);
// dL/dw from x and dL/dy: -> [K, Cin, Cout]
Tensor conv1d_weight_grad(const Tensor& x, const Tensor& grad_y, std::int64_t kernel, const Conv1dGeometry& g);

}  // namespace mograd
