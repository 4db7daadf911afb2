#pragma once
// `mograd repro`: the thesis's experiments in one command — synthesise the corpus (unless
// --data), train the cleaner, the regressor + autoencoder and Holden's baseline, and the GAN
// under visemes, noisy and controls guidance, evaluate them with `mograd eval`'s own code,
// and write DIR/report.html (train/report/report_sections.h) with a summary on the terminal.
#include <CLI/CLI.hpp>
#include <string>

namespace mograd {

struct ReproArgs {
  bool quick = false, full = false, resume = false;
  std::string data, out = "repro", budget;  // budget: the hidden --budget (tests: tiny)
};

void add_repro_command(CLI::App& app, ReproArgs& args);
int run_repro(const ReproArgs& args);

}  // namespace mograd
