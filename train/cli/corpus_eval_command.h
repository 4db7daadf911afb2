#pragma once
// `mograd eval corpus`: how far a corpus's clean and noisy tracks are from real captures
// (train/eval/realism.h): a table of realism statistics beside each capture, a verdict per
// statistic (inside or outside the real takes' spread), and with --svg their distributions
// and spectra overlaid. docs/corpus-realism.md.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mograd {

struct CorpusEvalArgs {
  std::string data, svg;
  std::vector<std::string> real;
  double fps = 0;  // Live Link Face captures: the capture rate (0: infer it)
  int resamples = 200;
  unsigned long long seed = 1;
  bool json = false, per_channel = false;
};

void add_corpus_eval_command(CLI::App& eval, CorpusEvalArgs& args);
int run_corpus_eval(const CorpusEvalArgs& args);

}  // namespace mograd
