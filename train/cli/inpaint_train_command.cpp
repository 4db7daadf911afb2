#include "train/cli/inpaint_train_command.h"

#include <cmath>
#include <fmt/format.h>

#include "train/cli/output_path.h"
#include "train/data/dataset_io.h"
#include "train/loop/progress.h"
#include "train/loop/training_run.h"
#include "train/cli/number_checks.h"

namespace mograd {

void add_inpaint_train_command(CLI::App& train, InpaintTrainArgs& a) {
  CLI::App* cmd = train.add_subcommand("inpaint", "The generative inpainting GAN of chapter 6 (fills erased frames)");
  cmd->add_option("--data", a.data, "Dataset (.h5) with a rig and train/val splits")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", a.options.run.out, "Checkpoint to write (.h5); also <out>.last.h5 and <out>.log.csv")
      ->required()
      ->check(a_file_to_replace());
  cmd->add_option("--guide", a.guide, "Guidance: none (default), keyframes, noisy, visemes or controls")
      ->check(CLI::IsMember({"none", "keyframes", "noisy", "visemes", "controls"}));
  cmd->add_option("--loss", a.loss, "Adversarial form of L_D: hinge (default) or wgan")
      ->check(CLI::IsMember({"hinge", "wgan"}));
  cmd->add_option("--group", a.options.group, "Train on this sequence group (default speech; '' = all)");
  cmd->add_option("--epochs", a.options.run.epochs, "Epochs (default 100)")->check(positive_integer());
  a.options.run.epochs = 100;
  cmd->add_option("--minutes", a.minutes, "Start no epoch after this many minutes (> 0; default: no limit)")->check(positive_number());
  cmd->add_option("--patience", a.options.run.patience, "Stop after this many epochs without a better validation error (0 = never, the default)")
      ->check(non_negative_integer());
  cmd->add_option("--batches-per-epoch", a.options.max_batches_per_epoch, "At most this many batches an epoch (0 = all windows)")
      ->check(non_negative_integer());
  cmd->add_flag("--resume", a.options.run.resume, "Continue from <out>.last.h5");
  cmd->add_flag("--quiet", a.options.run.quiet, "No progress output");
  cmd->add_flag("--skip-nonfinite", a.options.run.skip_nonfinite, kSkipNonfiniteHelp);
  cmd->add_option("--batch", a.options.batch, "Windows per batch (default 32)")->check(positive_integer());
  cmd->add_option("--chunks", a.options.chunks,
                  "Train each batch as this many chunks, each with its own random draws (default: whole batches); they "
                  "decide the results: `mpirun -np N` needs at least N and gives the bits of one process with the same "
                  "--chunks")
      ->check(integer_in(1, 1024));
  cmd->add_option("--frames", a.config.frames, "Window length in frames at 25 fps (default 200)")->check(integer_in(16, 100000));
  cmd->add_option("--overlap", a.options.overlap, "Overlap of consecutive windows (default 0.5)")->check(number_in(0.0, 0.95));
  cmd->add_option("--lr", a.options.lr, "Adam learning rate of both networks (default 1e-3)")->check(positive_number());
  cmd->add_option("--alpha-gt", a.options.loss.alpha_gt, "alpha_gt in L_feat (default 10)")->check(non_negative_number());
  cmd->add_option("--w-adv", a.options.loss.adversarial, "Weight of L_G's adversarial term (default 0.05; the thesis 1)")
      ->check(non_negative_number());
  cmd->add_flag("--alpha-on-kept", a.options.loss.alpha_on_kept, "alpha_gt weighs the kept frames as the thesis writes (default: the erased ones)");
  cmd->add_flag("!--no-fit-distance-scale", a.options.fit_distance_scale, "The critic reads raw distances in cm (default: scaled to the weights' rms)");
  cmd->add_option("--feat-loss", a.feat_loss,
                  "L_feat's error: squared (default, mograd's: the gaps are scored by MSE) or absolute (the thesis's)")
      ->check(CLI::IsMember({"squared", "absolute"}));
  cmd->add_option("--select", a.select,
                  "The best checkpoint: error+velocity (default: the lowest sum of the validation error and velocity "
                  "error, each over linear interpolation's), error+marginal (the same with L_marg in place of the "
                  "velocity error), lifelike (among the epochs below linear's error, the one whose fills move and "
                  "blink as the truth does) or error (the lowest validation error)")
      ->check(CLI::IsMember({"error+velocity", "error+marginal", "lifelike", "error"}));
  cmd->add_option("--variety", a.options.loss.variety,
                  "Fills per window in the G step, each from its own noise, L_feat taken from the nearest to the "
                  "truth (mograd's; default 1, the thesis's one fill)")
      ->check(integer_in(1, 64));
  cmd->add_option("--w-feat", a.options.loss.feat, "Weight of L_feat (default 1)")->check(non_negative_number());
  cmd->add_option("--w-dis", a.options.loss.dis, "Weight of L_dis (default 1)")->check(non_negative_number());
  cmd->add_option("--w-gp", a.options.loss.gp, "Weight of the gradient penalty (default 10)")->check(non_negative_number());
  cmd->add_option("--w-marg", a.w_marg,
                  "Weight of L_marg, the distance between the fills' and the truth's distributions of values and steps "
                  "in the gaps, timing aside (mograd's; default 0.1, and 0 under controls guidance; 0: none, the "
                  "thesis's L_G)")
      ->check(non_negative_number());
  cmd->add_option("--cell", a.cell, "The generator's recurrent cell: lstm (default, the thesis's) or gru")
      ->check(CLI::IsMember({"lstm", "gru"}));
  cmd->add_option("--fill", a.fill,
                  "What the generator reads in a gap and outputs: linear-residual (default, mograd's: it reads the "
                  "straight line through the gap and outputs what it adds to it), over-linear (it reads zeros and adds "
                  "to the line) or whole (zeros in, the whole fill out: the thesis's G)")
      ->check(CLI::IsMember({"linear-residual", "over-linear", "whole"}));
  cmd->add_option("--layers", a.config.layers, "Bidirectional recurrent layers (default 2)")->check(integer_in(1, 16));
  cmd->add_option("--hidden", a.config.hidden, "Hidden units per direction (default 128)")->check(integer_in(1, 4096));
  cmd->add_option("--dropout", a.config.dropout, "Dropout between the recurrent layers (default 0.3)")->check(number_in(0.0, 0.95));
  cmd->add_option("--seed", a.options.seed, "Random seed (default 1)")->check(non_negative_integer());
  refuse_outputs_over_inputs(cmd, {{"--out", training_side_files}}, {"--data"});
}

int run_inpaint_train(InpaintTrainArgs a) {
  const Dataset ds = read_dataset(a.data);
  a.config.channels = ds.channels;
  a.config.guide = parse_inpaint_guide(a.guide);
  a.options.loss.marginal = a.w_marg.value_or(default_marginal_weight(a.config.guide));
  a.config.cell = parse_recurrent_cell(a.cell);
  a.config.fill = parse_inpaint_fill(a.fill);
  a.options.loss.feat_squared = a.feat_loss == "squared";
  a.options.select = parse_inpaint_selection(a.select);
  a.options.loss.form = parse_adversarial_form(a.loss);
  a.options.run.max_seconds = a.minutes * 60.0;
  a.options.run.data = a.data;
  const InpaintTrainResult r = train_inpaint(ds, a.config, a.options);
  const char* error = validation_error_name(a.options.loss);
  if (std::isnan(r.best.error)) {  // resumed, and no epoch since beat the earlier best
    fmt::print("{}: best epoch {} of {} by {}, from before the resume (its figures are in {}), trained in {}\n",
               a.options.run.out, r.best_epoch, r.epochs, inpaint_selection_name(a.options.select),
               TrainingRun::log_path(a.options.run.out), format_duration(r.seconds));
    return 0;
  }
  fmt::print("{}: best epoch {} of {} by {} (validation {} over erased frames {:.6f}, velocity error {:.3f}; linear "
             "interpolation's {:.6f} and {:.3f}), trained in {}\n",
             a.options.run.out, r.best_epoch, r.epochs, inpaint_selection_name(a.options.select), error, r.best.error,
             r.best.velocity_log_error, r.linear.error, r.linear.velocity_log_error, format_duration(r.seconds));
  if (!std::isnan(r.best.truth_blinks))
    fmt::print("{}: in the erased frames its fills blink {:.1f} times and close the lips {:.0f}, the truth {:.1f} and "
               "{:.0f}, linear interpolation {:.1f} and {:.0f}\n",
               a.options.run.out, r.best.blinks, r.best.lip_closures, r.best.truth_blinks, r.best.truth_lip_closures,
               r.linear.blinks, r.linear.lip_closures);
  if (r.best.error < r.linear.error && !clearly_below(r.best, r.linear))
    fmt::print(stderr,
               "note: {}: the best model beats linear interpolation on the validation set by less than two standard "
               "errors of the windows' differences ({} {:.6f} against {:.6f}): on other takes it may not.\n",
               a.options.run.out, error, r.best.error, r.linear.error);
  if (!(r.best.error < r.linear.error))
    fmt::print(stderr,
               "warning: {}: the best model is WORSE than linear interpolation on the validation set ({} {:.6f} against "
               "{:.6f}): its fills are further from the animation than a straight line. Train longer (--epochs), on "
               "more data, or check the data.\n",
               a.options.run.out, error, r.best.error, r.linear.error);
  return 0;
}

}  // namespace mograd
