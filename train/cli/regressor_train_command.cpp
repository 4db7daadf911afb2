#include "train/cli/regressor_train_command.h"

#include <chrono>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sstream>

#include "train/cli/output_path.h"
#include "train/data/dataset_io.h"
#include "train/loop/progress.h"
#include "train/loop/training_run.h"
#include "train/cli/number_checks.h"

namespace mograd {

void add_regressor_train_command(CLI::App& train, RegressorTrainArgs& a) {
  RegressorTrainOptions& o = a.options;
  CLI::App* cmd = train.add_subcommand("regressor", "The editing system of chapter 5 (control curves -> animation), all three face groups");
  cmd->add_option("--data", a.data, "Dataset (.h5) with a rig")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o.out, "Model to write (.h5); the stages' checkpoints and logs go to <out>.runs/")
      ->required()
      ->check(a_file_to_replace());
  cmd->add_option("--baseline", a.baseline, "none (default: U-Net regressor + autoencoder) or holden (Holden et al. 2016)")
      ->check(CLI::IsMember({"none", "holden"}));
  cmd->add_option("--group", o.group, "Train on the sequences of this group (default speech)");
  cmd->add_option("--holdout", a.holdout, "Subjects left out for testing, comma-separated (default: the test split's; 'none')");
  cmd->add_option("--epochs", o.epochs, fmt::format("Epochs per stage (default {})", o.epochs))->check(positive_integer());
  cmd->add_option("--minutes", a.minutes, "Time budget for all stages together (> 0; default: no limit)")->check(positive_number());
  cmd->add_option("--patience", o.patience, fmt::format("Stop a stage after this many epochs without a better validation loss (default {}; 0 = never)", o.patience))
      ->check(non_negative_integer());
  cmd->add_flag("--resume", o.resume, "Continue every stage from its <out>.runs/*.last.h5");
  cmd->add_flag("--quiet", o.quiet, "No progress output");
  cmd->add_flag("--skip-nonfinite", o.skip_nonfinite, kSkipNonfiniteHelp);
  cmd->add_option("--batch", o.batch, "Windows per batch (default 128)")->check(positive_integer());
  cmd->add_option("--batches-per-epoch", o.max_batches_per_epoch, "At most this many batches an epoch of each stage (0 = all windows)")
      ->check(non_negative_integer());
  cmd->add_option("--chunks", o.chunks,
                  "Train each batch as this many chunks, each with its own BatchNorm statistics (default 1: the whole "
                  "batch's); they decide the results: `mpirun -np N` needs at least N and gives the bits of one process "
                  "with the same --chunks")
      ->check(integer_in(1, 1024));
  cmd->add_option("--window", o.window, "Window length in frames (default 64)")->check(positive_integer());
  cmd->add_option("--overlap", o.overlap, "Overlap of consecutive windows (default 0.75)")->check(number_in(0.0, 0.95));
  cmd->add_option("--lr", o.lr, "Adam learning rate (default 1e-3)")->check(positive_number());
  cmd->add_option("--beta", o.beta, fmt::format("Weight of the L2 penalty on the kernels (default {:g})", o.beta))->check(non_negative_number());
  cmd->add_option("--alpha", o.alpha, "Weight of L_distance in stage 2 (default 1)")->check(non_negative_number());
  cmd->add_option("--noise", o.noise, "Share of control values salt-and-peppered in stage 2 (default 0.2)")->check(number_in(0.0, 1.0));
  cmd->add_flag("!--keep-regressor-statistics", o.track_stacked_statistics,
                "Stage 2: keep the frozen regressor's BatchNorm statistics from stage 1 (default: they follow the noisy inputs, as in the thesis)");
  cmd->add_option("--train-share", o.train_share, "Share of the sequences trained on, the rest validates (default 0.95)")
      ->check(number_in(0.05, 0.99));
  cmd->add_option("--widths", o.architecture.widths, "U-Net widths per level (default 32,64,128)")->delimiter(',')->check(positive_integer());
  cmd->add_option("--blocks", o.architecture.blocks_per_level, "Conv blocks per U-Net level (default 2)")->check(integer_in(1, 8));
  cmd->add_option("--seed", o.seed, "Random seed (default 1)")->check(non_negative_integer());
  refuse_outputs_over_inputs(cmd, {{"--out", regressor_run_files}}, {"--data"});
}

std::vector<std::string> parse_holdout(const std::string& text, const Dataset& ds, const std::string& group) {
  if (text.empty()) return test_subjects(ds, group);
  if (text == "none") return {};
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string s; std::getline(ss, s, ',');)
    if (!s.empty()) out.push_back(s);
  return out;
}

int run_regressor_train(RegressorTrainArgs a) {
  const Dataset ds = read_dataset(a.data);
  RegressorTrainOptions& o = a.options;
  o.data = a.data;
  o.architecture.system = a.baseline == "holden" ? EditingArchitecture::holden : EditingArchitecture::ours;
  o.budget_seconds = a.minutes * 60.0;
  o.heldout = parse_holdout(a.holdout, ds, o.group);
  if (!o.quiet)
    fmt::print("{}: training {} on the '{}' sequences, holding out {}\n", a.data,
               a.baseline == "holden" ? "the Holden et al. 2016 baseline" : "the U-Net regressor and autoencoder", o.group,
               o.heldout.empty() ? "no subject" : fmt::format("{}", fmt::join(o.heldout, ", ")));
  const auto start = std::chrono::steady_clock::now();
  const auto system = train_editing_system(ds, o);
  fmt::print("{}: {} parameters, trained in {}\n", o.out, system->parameter_count(),
             format_duration(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
  return 0;
}

}  // namespace mograd
