#include "train/models/regressor.h"

#include <fmt/format.h>

namespace mograd {

GroupEditor::GroupEditor(std::int64_t controls, std::int64_t outputs, Generator& gen, const UNetOptions& options) {
  regressor_ = register_module("regressor", std::make_shared<UNet1D>(controls, outputs, gen, options));
  stacked_regressor_ = register_module("stacked_regressor", std::make_shared<UNet1D>(controls, outputs, gen, options));
  autoencoder_ = register_module("autoencoder", std::make_shared<UNet1D>(outputs, outputs, gen, options));
}

std::string GroupEditor::describe() const {
  return fmt::format("GroupEditor({} controls -> {} channels: U-Net regressor, stacked U-Net autoencoder)",
                     regressor_->in_channels(), regressor_->out_channels());
}

Var GroupEditor::run(const Var& controls, EditingMethod method) {
  switch (method) {
    case EditingMethod::regressor: return regressor_->forward(controls);
    case EditingMethod::ours: return autoencoder_->forward(stacked_regressor_->forward(controls));
    case EditingMethod::holden: break;
  }
  fail("[editing] a U-Net editing model has no '{}' output (train one with --baseline holden)", editing_method_name(method));
}

void GroupEditor::stack() { stacked_regressor_->load_state_dict(regressor_->state_dict()); }

}  // namespace mograd
