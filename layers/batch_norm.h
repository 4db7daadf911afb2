#pragma once
// BatchNorm1D over the channel axis of sequences [B, T, C] (or of feature rows [N, C]):
// the statistics of channel c are taken over every other axis (B and T).
//
//   training: μ = mean(x), σ² = mean((x − μ)²)                      (biased, for normalising)
//             y = (x − μ) / √(σ² + eps) · weight + bias
//             running_mean ← (1 − m)·running_mean + m·μ
//             running_var  ← (1 − m)·running_var  + m·σ²·n/(n − 1)  (unbiased, n = B·T)
//             num_batches_tracked ← num_batches_tracked + 1
//   eval:     y = (x − running_mean) / √(running_var + eps) · weight + bias
//
// As PyTorch's nn.BatchNorm1d: momentum m = 0.1 by default, or a cumulative average
// (m = 1 / num_batches_tracked) when momentum is unset; eps = 1e-5; weight = 1, bias = 0.
// Differentiable to any order through x, weight and bias (and through the batch statistics
// in training): training mode is one fused node whose backward is a fused kernel for plain
// first-order steps and the same formula in Var ops when the backward is itself recorded
// (create_graph); eval mode is a composite of Var ops (see batch_norm.cpp).
//
// The running statistics are buffers, updated in place under NoGradGuard in every training
// forward pass — also when the module's parameters are frozen (requires_grad(false)): the
// ch. 5 autoencoder is trained behind a frozen regressor whose BatchNorm statistics still
// track the data. Nothing is updated in eval mode. num_batches_tracked is a float64 scalar
// (exact up to 2^53), since mograd tensors hold floating point only.
#include <optional>

#include "layers/module.h"

namespace mograd {

struct BatchNormOptions {
  double eps = 1e-5;
  std::optional<double> momentum = 0.1;  // nullopt: cumulative moving average
  bool affine = true;                    // learnable weight and bias
  bool track_running_stats = true;       // false: batch statistics in eval too, no buffers
  Dtype dtype = Dtype::f32;
};

// The functional form (PyTorch's F.batch_norm, channels last). With `training`, batch
// statistics normalise x and, when running_mean/running_var are defined, those buffers are
// updated in place with `momentum`; otherwise the running statistics normalise x.
// weight and bias may be undefined (no affine transform).
Var batch_norm(const Var& x, Tensor running_mean, Tensor running_var, const Var& weight, const Var& bias, bool training,
               double momentum, double eps);

// Training-mode batch normalisation written with Var ops only (several nodes): the reference
// the fused node is tested against.
Var batch_norm_reference(const Var& x, const Var& weight, const Var& bias, double eps = 1e-5);

class BatchNorm1D : public UnaryModule {
 public:
  explicit BatchNorm1D(std::int64_t channels, BatchNormOptions options = {});
  Var forward(const Var& x) override;
  std::string describe() const override;

  // The forward pass with the given affine parameters in place of the module's own (for
  // gradient checks); statistics are handled exactly as in forward().
  Var apply(const Var& x, const Var& weight, const Var& bias);

  std::int64_t channels() const { return channels_; }
  const BatchNormOptions& options() const { return options_; }
  Var* weight() { return weight_; }  // [C], or null when not affine
  Var* bias() { return bias_; }      // [C], or null
  const Tensor& running_mean() const { return *running_mean_; }  // [C]
  const Tensor& running_var() const { return *running_var_; }    // [C]
  double num_batches_tracked() const;

 private:
  std::int64_t channels_;
  BatchNormOptions options_;
  Var* weight_ = nullptr;
  Var* bias_ = nullptr;
  Tensor* running_mean_ = nullptr;
  Tensor* running_var_ = nullptr;
  Tensor* num_batches_tracked_ = nullptr;
};

}  // namespace mograd
