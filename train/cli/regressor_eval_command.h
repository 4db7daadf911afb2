#pragma once
// `mograd eval regressor`: Table 5.1, Fig. 5.8, Fig. 5.10, the robustness test and the claims
// (train/eval/editing_eval.h) on held-out subjects, either for given models or
// leave-one-subject-out, training both systems once per held-out subject (--loso K).
#include <CLI/CLI.hpp>
#include <string>

#include "train/models/regressor_training.h"

namespace mograd {

struct RegressorEvalArgs {
  std::string data, model, holden, subjects, svg, lip_svg, work;
  int loso = 0;
  double minutes = 0;  // --loso: the time budget of each training (per fold and system)
  bool json = false;
  RegressorTrainOptions train;  // --loso: how each fold trains
};

// Adds "regressor" under the `eval` subcommand.
void add_regressor_eval_command(CLI::App& eval, RegressorEvalArgs& args);
int run_regressor_eval(RegressorEvalArgs args);

}  // namespace mograd
