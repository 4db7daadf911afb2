#pragma once
// `mograd train inpaint`: the chapter 6 inpainting GAN (train/models/inpaint_training.h).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "train/models/inpaint_gan.h"
#include "train/models/inpaint_training.h"

namespace mograd {

struct InpaintTrainArgs {
  std::string data, guide = "none", loss = "hinge", cell = "lstm";
  std::string fill = "linear-residual", feat_loss = "squared", select = "error+velocity";
  InpaintConfig config;
  InpaintTrainOptions options;
  double minutes = 0;
  std::optional<double> w_marg;  // unset: default_marginal_weight of the guidance
};

// Adds "inpaint" under the `train` subcommand.
void add_inpaint_train_command(CLI::App& train, InpaintTrainArgs& args);
int run_inpaint_train(InpaintTrainArgs args);

}  // namespace mograd
