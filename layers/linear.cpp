#include "layers/linear.h"

#include <fmt/format.h>

#include "autograd/ops.h"
#include "layers/init.h"

namespace mograd {

Linear::Linear(std::int64_t in, std::int64_t out, Generator& gen, LinearOptions options) : in_(in), out_(out) {
  if (in < 1 || out < 1) fail("[Linear] sizes must be positive, got {} -> {}", in, out);
  weight_ = &register_parameter("weight", kaiming_uniform({in, out}, in, gen, options.dtype));
  if (options.bias) bias_ = &register_parameter("bias", fan_in_uniform({out}, in, gen, options.dtype));
}

Var linear(const Var& x, const Var& weight, const Var& bias) {
  std::int64_t in = weight.shape()[0];
  if (x.rank() < 1 || x.shape()[x.rank() - 1] != in)
    fail("[Linear] expected input [..., {}], got {}", in, x.shape().str());
  Var y = matmul(x, weight);
  return bias.defined() ? y + bias : y;
}

Var Linear::forward(const Var& x) { return linear(x, *weight_, bias_ ? *bias_ : Var()); }

std::string Linear::describe() const { return fmt::format("Linear({} -> {}{})", in_, out_, bias_ ? "" : ", no bias"); }

}  // namespace mograd
