#pragma once
// Activation modules (elementwise, any shape) and Dropout, so that they can sit in a
// Sequential. The functions themselves are autograd ops (autograd/ops.h), differentiable to
// any order.
#include "layers/module.h"
#include "tensor/random.h"

namespace mograd {

// x·mask / (1 − p) with mask ~ Bernoulli(1 − p) per element, drawn from `gen` (inverted
// dropout, as PyTorch): the expectation is x. Identity when not training or p = 0; zeros
// when p = 1. The mask is a constant, so the op stays differentiable to any order.
Var dropout(const Var& x, double p, bool training, Generator& gen);

class ELU : public UnaryModule {
 public:
  explicit ELU(double alpha = 1.0) : alpha_(alpha) {}
  Var forward(const Var& x) override;
  std::string describe() const override;
  double alpha() const { return alpha_; }

 private:
  double alpha_;
};

class LeakyReLU : public UnaryModule {
 public:
  explicit LeakyReLU(double slope = 0.01) : slope_(slope) {}
  Var forward(const Var& x) override;
  std::string describe() const override;

 private:
  double slope_;
};

class Sigmoid : public UnaryModule {
 public:
  Var forward(const Var& x) override;
  std::string describe() const override { return "Sigmoid"; }
};

class Tanh : public UnaryModule {
 public:
  Var forward(const Var& x) override;
  std::string describe() const override { return "Tanh"; }
};

// Dropout in training mode, identity in eval. The generator is held by reference (it must
// outlive the module) so that one seeded, checkpointed generator drives a whole run.
class Dropout : public UnaryModule {
 public:
  explicit Dropout(double p, Generator& gen = default_generator());
  Var forward(const Var& x) override;
  std::string describe() const override;
  double p() const { return p_; }

 private:
  double p_;
  Generator* gen_;
};

}  // namespace mograd
