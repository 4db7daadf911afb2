#pragma once
// Conv1D: a 1-D convolution over time in mograd's sequence layout.
//   x [B, T, Cin] -> y [B, Tout, Cout],  weight [K, Cin, Cout],  bias [Cout] (optional)
//   y[b, t, o] = bias[o] + Σ_k Σ_c x_pad[b, t·stride + k·dilation, c] · weight[k, c, o]
//   Tout = ⌊(T + 2·padding − dilation·(K − 1) − 1) / stride⌋ + 1
// One recorded node per call (autograd/ops_conv.cpp), differentiable to any order.
//
// Initialisation as PyTorch's nn.Conv1d: weight and bias U(−1/√fan_in, 1/√fan_in) with
// fan_in = Cin·K (Kaiming-uniform with a = √5), drawn from the given generator in that order.
#include "layers/module.h"
#include "tensor/conv1d.h"
#include "tensor/random.h"

namespace mograd {

struct Conv1DOptions {
  std::int64_t stride = 1;
  std::int64_t padding = 0;  // zeros on both sides of the time axis
  std::int64_t dilation = 1;
  bool bias = true;
  Dtype dtype = Dtype::f32;
};

class Conv1D : public UnaryModule {
 public:
  Conv1D(std::int64_t in_channels, std::int64_t out_channels, std::int64_t kernel, Generator& gen, Conv1DOptions options = {});
  Var forward(const Var& x) override;
  std::string describe() const override;

  // The layer's op with the given parameters in place of its own (same shapes; bias may be
  // undefined): what SpectralNorm runs with the normalised weight, and what gradient checks
  // differentiate with respect to the parameters.
  Var apply(const Var& x, const Var& weight, const Var& bias) const;
  // elu(forward(x), alpha) as one fused node (conv1d_elu; alpha > 0).
  Var forward_elu(const Var& x, double alpha);

  std::int64_t in_channels() const { return in_; }
  std::int64_t out_channels() const { return out_; }
  std::int64_t kernel_size() const { return kernel_; }
  const Conv1dGeometry& geometry() const { return geometry_; }
  std::int64_t output_length(std::int64_t length) const { return conv1d_output_length(length, kernel_, geometry_); }

  Var& weight() { return *weight_; }  // [K, Cin, Cout]
  Var* bias() { return bias_; }       // [Cout], or null
  const Var& weight() const { return *weight_; }
  const Var* bias() const { return bias_; }

 private:
  void check(const Var& x, const Var& weight, const Var& bias) const;  // shapes, with errors naming the layer

  std::int64_t in_, out_, kernel_;
  Conv1dGeometry geometry_;
  Var* weight_;
  Var* bias_ = nullptr;
};

}  // namespace mograd
