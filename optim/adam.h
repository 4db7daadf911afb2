#pragma once
// Adam and AdamW, PyTorch's torch.optim.Adam / AdamW semantics (no amsgrad). Per
// parameter, t its own update count (1 on its first update):
//   AdamW only:  p = p − lr · weight_decay · p         (decoupled decay, before the update)
//   Adam only:   g = g + weight_decay · p              (L2, coupled into the gradient)
//   m = β1 · m + (1 − β1) · g
//   v = β2 · v + (1 − β2) · g²
//   p = p − lr · m̂ / (√v̂ + eps),   m̂ = m / (1 − β1^t),   v̂ = v / (1 − β2^t)
// computed as PyTorch does: p − (lr / (1 − β1^t)) · m / (√v / √(1 − β2^t) + eps). eps
// is outside the square root.
// State: "<kind>.exp_avg.<param>" (m) and "<kind>.exp_avg_sq.<param>" (v), kind "adam"
// or "adamw".
#include "optim/optimizer.h"

namespace mograd {

struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;  // L2 added to the gradient
};

struct AdamWOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 1e-2;  // decoupled (PyTorch's AdamW default)
};

class Adam : public Optimizer {
 public:
  explicit Adam(NamedParameters params, AdamOptions options = {});
  double beta1() const { return beta1_; }
  double beta2() const { return beta2_; }
  double eps() const { return eps_; }
  double weight_decay() const { return weight_decay_; }
  bool decoupled_weight_decay() const { return decoupled_; }

 protected:
  Adam(const char* kind, NamedParameters params, double lr, double beta1, double beta2, double eps,
       double weight_decay, bool decoupled);
  void update(Tensor& param, const Tensor& grad, std::span<Tensor> buffers, std::int64_t step) override;
  bool buffer_is_non_negative(std::size_t b) const override { return b == 1; }  // exp_avg_sq

 private:
  double beta1_, beta2_, eps_, weight_decay_;
  bool decoupled_;
};

// Adam with decoupled weight decay (Loshchilov & Hutter): the decay shrinks the parameter
// directly and never enters m or v.
class AdamW : public Adam {
 public:
  explicit AdamW(NamedParameters params, AdamWOptions options = {});
};

}  // namespace mograd
