#pragma once
// How much `mograd repro` trains: the corpus preset and the options each step adds to the
// commands' own defaults. --quick caps each training by wall time (their sum is in
// docs/reproducing.md; on the demo corpus, so it shows the pipeline, not the thesis-sized results),
// --full is the thesis-preset budget of docs/reproducing.md, and the hidden "tiny" one is for the tests.
#include <string>
#include <vector>

namespace mograd {

struct ReproBudget {
  std::string name, preset;
  std::vector<std::string> cleaner, regressor, holden, gan;  // train options
  std::vector<std::string> cleaner_eval, gan_eval;           // eval options
  // Fig. 4.7's sweep: the four variants trained alike at each window length (seconds), on
  // more epochs than the main model and without early stopping, as §4.4 says.
  std::vector<std::string> cleaner_ablation, windows;
  std::vector<std::string> loso;  // eval regressor's leave-one-subject-out: folds and each fold's training
};

// "quick", "full" or "tiny"; anything else is an error listing those.
ReproBudget repro_budget(const std::string& name);

}  // namespace mograd
