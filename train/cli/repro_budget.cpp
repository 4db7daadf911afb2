#include "train/cli/repro_budget.h"

#include "tensor/error.h"

namespace mograd {

// Every budget but tiny scores four gaps per test window (gan_eval): one gap per window holds
// too few blinks to judge a rate within 30 % (bench/RESULTS.md, 2026-12-25 13:26).
ReproBudget repro_budget(const std::string& name) {
  if (name == "quick")
    // Epoch counts well past the commands' defaults, each capped by a wall-time budget, so
    // a loaded machine trains fewer epochs but does not take longer (docs/reproducing.md).
    return {"quick",
            "demo",
            {"--epochs", "100", "--minutes", "1"},
            {"--epochs", "400", "--minutes", "2.5"},
            {"--epochs", "400", "--minutes", "1"},
            {"--epochs", "2000", "--minutes", "2"},
            {"--drift-minutes", "2"},
            {"--gaps-per-window", "4"},
            {"--epochs", "100", "--minutes", "0.25", "--patience", "0"},
            {"0.5", "1", "1.7", "2", "4"},
            {"--loso", "3", "--epochs", "400", "--minutes", "0.5"}};
  if (name == "full")
    // The thesis runs of the chapter pages (docs/cleaner.md, editing.md, inpainting.md).
    return {"full",  "thesis", {"--epochs", "20", "--patience", "0"}, {"--minutes", "10"}, {"--minutes", "4"},
            {"--epochs", "200"}, {}, {"--gaps-per-window", "4"}, {"--epochs", "30", "--patience", "0"}, {"0.5", "1", "1.7", "2", "4"},
            {"--loso", "3", "--minutes", "3"}};
  if (name == "tiny")
    // The smallest models the CLI tests train in seconds.
    return {"tiny",
            "demo",
            {"--epochs", "1", "--hidden", "16", "--layers", "1"},
            {"--epochs", "1", "--widths", "8,16"},
            {"--epochs", "1"},
            {"--frames", "48", "--hidden", "8", "--batch", "8", "--epochs", "1"},
            {"--no-baselines", "--drift-minutes", "0"},
            {"--gap", "20"},
            {"--epochs", "1", "--hidden", "16", "--layers", "1"},
            {"2"},
            {"--loso", "3", "--epochs", "1", "--widths", "8,16"}};
  fail("[repro] unknown budget '{}': expected quick, full or tiny", name);
}

}  // namespace mograd
