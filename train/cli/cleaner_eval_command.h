#pragma once
// `mograd eval cleaner`: Tables 4.1 and 4.2 with the thesis's figures beside ours, blink
// closure rates, the error per frame rate, drift on a 10-minute sequence, the ablations of
// Fig. 4.7, and (with --plots) curves like Fig. 4.3–4.5.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mograd {

struct CleanerEvalArgs {
  std::string model, data, group = "performance", plots;
  std::vector<std::string> ablations;  // checkpoints of the ablation variants
  bool json = false, no_baselines = false, retrain_baselines = false;
  double drift_minutes = 10.0;
};

void add_cleaner_eval_command(CLI::App& eval, CleanerEvalArgs& args);
int run_cleaner_eval(const CleanerEvalArgs& args);

}  // namespace mograd
