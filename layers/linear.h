#pragma once
// Linear: y = x·W + b over the last axis. x [..., in] -> y [..., out].
// W is stored [in, out] so that the forward pass is one GEMM with no transpose, over all
// leading dimensions folded together ([B, T, in] is one [B·T, in] matrix).
#include "layers/module.h"
#include "tensor/random.h"

namespace mograd {

// x·weight + bias over the last axis; bias may be undefined.
Var linear(const Var& x, const Var& weight, const Var& bias);

struct LinearOptions {
  bool bias = true;
  Dtype dtype = Dtype::f32;
};

class Linear : public UnaryModule {
 public:
  Linear(std::int64_t in, std::int64_t out, Generator& gen, LinearOptions options = {});
  Var forward(const Var& x) override;
  std::string describe() const override;

  std::int64_t in_features() const { return in_; }
  std::int64_t out_features() const { return out_; }
  Var& weight() { return *weight_; }  // [in, out]
  Var* bias() { return bias_; }       // [out], or null

 private:
  std::int64_t in_, out_;
  Var* weight_;
  Var* bias_ = nullptr;
};

}  // namespace mograd
