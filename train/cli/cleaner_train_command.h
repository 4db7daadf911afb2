#pragma once
// `mograd train cleaner`: the chapter 4 cleaner (train/models/cleaner_training.h).
#include <CLI/CLI.hpp>
#include <string>

#include "train/models/cleaner.h"
#include "train/models/cleaner_training.h"

namespace mograd {

struct CleanerTrainArgs {
  std::string data, group, variant = "full", output = "derivative", cell = "lstm";
  CleanerConfig config;
  CleanerTrainOptions options;
  double minutes = 0;
};

// Adds "cleaner" under the `train` subcommand.
void add_cleaner_train_command(CLI::App& train, CleanerTrainArgs& args);
int run_cleaner_train(CleanerTrainArgs args);

}  // namespace mograd
