#pragma once
// The report `mograd repro` writes: what ran where and how long each step took, then one
// section per chapter — the thesis's tables with its figures beside ours, each claim marked,
// the figures the evaluations drew — and every model's training curve.
#include <string>
#include <vector>

#include "train/report/json_rows.h"
#include "train/report/html_report.h"
#include "train/report/machine.h"

namespace mograd::report {

struct Step {
  std::string name, command;  // command: the equivalent `mograd …` line
  double seconds = 0.0;
  // How this run took it (mograd repro --resume): "" ran here; otherwise read back from an
  // earlier run in the same directory, or a training continued from its last checkpoint
  // (the seconds are then this run's part only).
  std::string how;
};

struct Figure {
  std::string caption, svg_path;
};

struct ReproResults {
  std::string budget, data;  // the budget (quick, full, tiny) and the corpus it ran on
  Machine machine;
  std::vector<Step> steps;
  // The --json rows of each evaluation.
  std::vector<JsonRow> cleaner, regressor, gan_visemes, gan_noisy, gan_controls;
  std::vector<JsonRow> regressor_thesis_beta;       // the editing system on §5.3's β = 1
  std::vector<JsonRow> regressor_loso;              // leave-one-subject-out, β = 1
  std::vector<JsonRow> gan_visemes_thesis_weights;  // the visemes GAN on §6.2.4's loss weights
  std::vector<JsonRow> gan_none;                    // occlusion: the unguided GAN
  std::vector<Figure> figures_ch4, figures_ch5, figures_ch6;
  std::vector<Figure> training_logs;  // caption + the *.log.csv path
};

// Every claim of the run, chapter by chapter (what the terminal summary lists too).
std::vector<Claim> all_claims(const ReproResults& r);

// report.html and its Markdown twin report.md (html_report.h).
struct RenderedReport {
  std::string html, markdown;
};
RenderedReport render_report(const ReproResults& r);

}  // namespace mograd::report
