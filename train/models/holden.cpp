#include "train/models/holden.h"

#include <fmt/format.h>

#include "layers/activations.h"
#include "layers/conv.h"
#include "layers/pooling.h"

namespace mograd {

HoldenNet::HoldenNet(std::int64_t controls, std::int64_t outputs, Generator& gen, const HoldenOptions& o) {
  if (o.kernel < 1 || o.kernel % 2 == 0) fail("[holden] the kernel must be odd to keep the length, got {}", o.kernel);
  if (o.hidden < 1) fail("[holden] the code needs at least one unit, got {}", o.hidden);
  const Conv1DOptions same{.padding = o.kernel / 2};
  encoder_ = register_module("encoder", std::make_shared<Sequential>());
  encoder_->emplace<Conv1D>(outputs, o.hidden, o.kernel, gen, same);
  encoder_->emplace<ELU>();
  encoder_->emplace<MaxPool1D>(2);
  decoder_ = register_module("decoder", std::make_shared<Sequential>());
  decoder_->emplace<Upsample1D>(2);
  decoder_->emplace<Conv1D>(o.hidden, outputs, o.kernel, gen, same);
  regressor_ = register_module("regressor", std::make_shared<Sequential>());
  regressor_->emplace<Conv1D>(controls, o.hidden, o.kernel, gen, same);
  regressor_->emplace<ELU>();
  regressor_->emplace<MaxPool1D>(2);
  regressor_->emplace<Conv1D>(o.hidden, o.hidden, o.kernel, gen, same);
  regressor_->emplace<ELU>();
}

std::string HoldenNet::describe() const { return "HoldenNet(conv autoencoder, 2-layer conv regressor to its code)"; }

Var HoldenNet::run(const Var& controls, EditingMethod method) {
  if (method != EditingMethod::holden)
    fail("[editing] a Holden baseline model has only the 'holden' output, not '{}'", editing_method_name(method));
  return decode(regress(controls));
}

}  // namespace mograd
