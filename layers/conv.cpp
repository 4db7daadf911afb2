#include "layers/conv.h"

#include <fmt/format.h>

#include "autograd/ops.h"
#include "layers/init.h"

namespace mograd {

Conv1D::Conv1D(std::int64_t in, std::int64_t out, std::int64_t kernel, Generator& gen, Conv1DOptions o)
    : in_(in), out_(out), kernel_(kernel), geometry_{.stride = o.stride, .padding = o.padding, .dilation = o.dilation} {
  if (in < 1 || out < 1 || kernel < 1) fail("[Conv1D] channels and kernel must be positive, got {} -> {}, kernel {}", in, out, kernel);
  if (o.stride < 1 || o.dilation < 1 || o.padding < 0)
    fail("[Conv1D] expected stride >= 1, dilation >= 1, padding >= 0, got stride {}, dilation {}, padding {}", o.stride,
         o.dilation, o.padding);
  const std::int64_t fan_in = in * kernel;
  weight_ = &register_parameter("weight", kaiming_uniform({kernel, in, out}, fan_in, gen, o.dtype));
  if (o.bias) bias_ = &register_parameter("bias", fan_in_uniform({out}, fan_in, gen, o.dtype));
}

void Conv1D::check(const Var& x, const Var& weight, const Var& bias) const {
  if (x.rank() != 3 || x.shape()[2] != in_)
    fail("[Conv1D] expected input [B, T, {}], got {} ({})", in_, x.shape().str(), describe());
  if (!(weight.shape() == Shape{kernel_, in_, out_}))
    fail("[Conv1D] expected weight [{}, {}, {}], got {}", kernel_, in_, out_, weight.shape().str());
  if (bias.defined() && !(bias.shape() == Shape{out_})) fail("[Conv1D] expected bias [{}], got {}", out_, bias.shape().str());
  if (output_length(x.shape()[1]) < 1)
    fail("[Conv1D] input of {} frames is too short for {} (it would give {} output frames)", x.shape()[1], describe(),
         output_length(x.shape()[1]));
}

Var Conv1D::apply(const Var& x, const Var& weight, const Var& bias) const {
  check(x, weight, bias);
  return conv1d(x, weight, bias, geometry_);
}

Var Conv1D::forward(const Var& x) { return apply(x, *weight_, bias_ ? *bias_ : Var()); }

Var Conv1D::forward_elu(const Var& x, double alpha) {
  const Var bias = bias_ ? *bias_ : Var();
  check(x, *weight_, bias);
  return conv1d_elu(x, *weight_, bias, geometry_, alpha);
}

std::string Conv1D::describe() const {
  std::string extra;
  if (geometry_.stride != 1) extra += fmt::format(", stride {}", geometry_.stride);
  if (geometry_.padding != 0) extra += fmt::format(", padding {}", geometry_.padding);
  if (geometry_.dilation != 1) extra += fmt::format(", dilation {}", geometry_.dilation);
  if (!bias_) extra += ", no bias";
  return fmt::format("Conv1D({} -> {}, kernel {}{})", in_, out_, kernel_, extra);
}

}  // namespace mograd
