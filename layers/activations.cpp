#include "layers/activations.h"

#include <fmt/format.h>

#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

Var dropout(const Var& x, double p, bool training, Generator& gen) {
  if (!(p >= 0.0 && p <= 1.0)) fail("[dropout] p must be in [0, 1], got {}", p);
  if (!training || p == 0.0) return x;
  if (p == 1.0) return x * Var(Tensor::zeros(x.shape(), x.dtype()));
  Tensor mask = mul_scalar(rand_bernoulli(x.shape(), 1.0 - p, gen, x.dtype()), 1.0 / (1.0 - p));
  return x * Var(std::move(mask));
}

Var ELU::forward(const Var& x) { return elu(x, alpha_); }
std::string ELU::describe() const { return alpha_ == 1.0 ? "ELU" : fmt::format("ELU(alpha {})", alpha_); }

Var LeakyReLU::forward(const Var& x) { return leaky_relu(x, slope_); }
std::string LeakyReLU::describe() const { return fmt::format("LeakyReLU(slope {})", slope_); }

Var Sigmoid::forward(const Var& x) { return sigmoid(x); }
Var Tanh::forward(const Var& x) { return tanh(x); }

Dropout::Dropout(double p, Generator& gen) : p_(p), gen_(&gen) {
  if (!(p >= 0.0 && p <= 1.0)) fail("[Dropout] p must be in [0, 1], got {}", p);
}

Var Dropout::forward(const Var& x) { return dropout(x, p_, is_training(), *gen_); }
std::string Dropout::describe() const { return fmt::format("Dropout(p {})", p_); }

}  // namespace mograd
