#pragma once
// How much `mograd repro` trains: the corpus preset and the options each step adds to the
// commands' own defaults. --quick caps its trainings at about 17 minutes in all on 2 cores at one
// thread (on the demo corpus, so it shows the pipeline, not the thesis-sized results),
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
};

// "quick", "full" or "tiny"; anything else is an error listing those.
ReproBudget repro_budget(const std::string& name);

}  // namespace mograd
