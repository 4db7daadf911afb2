#pragma once
// `mograd train regressor`: ch. 5's editing networks, three face groups in one command
// (train/models/regressor_training.h), or the Holden et al. 2016 baseline (--baseline holden).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "train/models/regressor_training.h"

namespace mograd {

struct RegressorTrainArgs {
  std::string data, baseline = "none", holdout;
  double minutes = 0;
  RegressorTrainOptions options;
};

// Adds "regressor" under the `train` subcommand.
void add_regressor_train_command(CLI::App& train, RegressorTrainArgs& args);
int run_regressor_train(RegressorTrainArgs args);

// "a,b" → {"a", "b"}; "none" → {}; "" → the dataset's test subjects (the default).
std::vector<std::string> parse_holdout(const std::string& text, const Dataset& ds, const std::string& group);

}  // namespace mograd
