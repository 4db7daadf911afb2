#pragma once
// The network of one face group in ch. 5's editing system, whatever its architecture:
// control curves [B, T, N_cp] (train-set mean subtracted) → blendshape weights
// [B, T, N_out] of that group. Fully convolutional, so T is free (a multiple of
// length_multiple()): trained on 64-frame windows, run on whole sequences.
#include <cstdint>
#include <string_view>

#include "layers/module.h"

namespace mograd {

// Which output: the U-Net regressor alone ("regressor only" in Table 5.1), ours, the full
// system (the regressor then the stacked autoencoder), or Holden et al. 2016's baseline (its
// regressor into its autoencoder's code, then the decoder).
enum class EditingMethod { regressor, ours, holden };
const char* editing_method_name(EditingMethod method);  // "regressor", "ours", "holden"
EditingMethod parse_editing_method(std::string_view name);

class GroupNet : public Module {
 public:
  // Fails naming the method when this architecture does not have that output.
  virtual Var run(const Var& controls, EditingMethod method) = 0;
  virtual bool has(EditingMethod method) const = 0;
  virtual std::int64_t length_multiple() const = 0;
};

}  // namespace mograd
