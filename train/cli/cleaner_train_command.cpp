#include "train/cli/cleaner_train_command.h"

#include <fmt/format.h>

#include "train/cli/output_path.h"
#include "train/data/dataset_io.h"
#include "train/loop/progress.h"
#include "train/cli/number_checks.h"

namespace mograd {

void add_cleaner_train_command(CLI::App& train, CleanerTrainArgs& a) {
  CLI::App* cmd = train.add_subcommand("cleaner", "The real-time cleaner of chapter 4 (noisy capture -> clean animation)");
  cmd->add_option("--data", a.data, "Dataset (.h5) with noisy tracks and train/val splits")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", a.options.run.out, "Checkpoint to write (.h5); also <out>.last.h5 and <out>.log.csv")
      ->required()
      ->check(a_file_to_replace());
  cmd->add_option("--group", a.group,
                  "Train on this sequence group when the data has it (default: every take with a noisy track; the "
                  "thesis's corpus is performance)");
  // Defaults: the demo corpus stops early (its validation set is small), in seconds.
  cmd->add_option("--epochs", a.options.run.epochs, "Epochs (default 100)")->check(positive_integer());
  a.options.run.epochs = 100;
  a.options.run.patience = 10;
  cmd->add_option("--minutes", a.minutes, "Start no epoch after this many minutes (> 0; default: no limit)")->check(positive_number());
  cmd->add_option("--patience", a.options.run.patience, "Stop after this many epochs without a better validation MSE (default 10; 0 = never)")
      ->check(non_negative_integer());
  cmd->add_option("--batches-per-epoch", a.options.max_batches_per_epoch, "At most this many batches an epoch (0 = all windows)")
      ->check(non_negative_integer());
  cmd->add_flag("--resume", a.options.run.resume, "Continue from <out>.last.h5");
  cmd->add_flag("--quiet", a.options.run.quiet, "No progress output");
  cmd->add_flag("--skip-nonfinite", a.options.run.skip_nonfinite, kSkipNonfiniteHelp);
  cmd->add_option("--batch", a.options.batch, "Windows per batch (default 32)")->check(positive_integer());
  cmd->add_option("--chunks", a.options.chunks,
                  "Cut each batch into this many chunks trained side by side, over threads and MPI ranks (default 2; at "
                  "least the rank count): the results depend on it, not on the threads or ranks")
      ->check(integer_in(1, 1024));
  cmd->add_option("--window", a.options.window_seconds, "Window length in seconds (default 2; the thesis: >= 1.7)")
      ->check(positive_number());
  cmd->add_option("--overlap", a.options.overlap, "Overlap of consecutive windows (default 0.5)")->check(number_in(0.0, 0.95));
  cmd->add_option("--lr", a.options.lr, "Adam learning rate (default 1e-3)")->check(positive_number());
  cmd->add_option("--clip-grad", a.options.clip_grad, "Max gradient norm (default 1; 0 = off)")->check(non_negative_number());
  cmd->add_option("--w-der", a.options.loss.der, "Weight of L_der (default 0.01)")->check(non_negative_number());
  cmd->add_option("--w-dis", a.options.loss.dis, "Weight of L_dis (default 0.1)")->check(non_negative_number());
  cmd->add_option("--alpha-dis", a.options.loss.alpha_dis, "alpha_dis inside L_dis (default 0.8)")->check(non_negative_number());
  cmd->add_option("--layers", a.config.layers, "Recurrent layers (default 2)")->check(integer_in(1, 16));
  cmd->add_option("--hidden", a.config.hidden, "Hidden units of each layer (default 128)")->check(integer_in(1, 4096));
  cmd->add_option("--cell", a.cell, "The recurrent cell: lstm (default, the thesis's) or gru")
      ->check(CLI::IsMember({"lstm", "gru"}));
  cmd->add_option("--order", a.config.order, "K, the derivatives predicted (default 1)")->check(integer_in(1, 4));
  cmd->add_option("--dropout", a.config.dropout, "Dropout (default 0.3)")->check(number_in(0.0, 0.95));
  cmd->add_option("--offset-decay", a.config.offset_decay_s,
                  "Time constant (s) of the output residual's offset from the input (default 0.2; see cleaner.h)")
      ->check(positive_number());
  cmd->add_option("--output", a.output,
                  "What the dense layer gives: derivative (default, the thesis's: the derivative estimate itself, "
                  "integrated and fed back) or anchored (mograd's: the input's derivative, a decaying offset and a "
                  "learned correction; docs/cleaner.md compares them)")
      ->check(CLI::IsMember({"derivative", "anchored"}));
  cmd->add_option("--variant", a.variant, "full (default), or an ablation: no_loop, no_corrective, no_loop_no_corrective")
      ->check(CLI::IsMember({"full", "no_loop", "no_corrective", "no_loop_no_corrective"}));
  cmd->add_option("--seed", a.options.seed, "Random seed (default 1)")->check(non_negative_integer());
  refuse_outputs_over_inputs(cmd, {{"--out", training_side_files}}, {"--data"});
}

int run_cleaner_train(CleanerTrainArgs a) {
  const Dataset ds = read_dataset(a.data);
  a.config.channels = ds.channels;
  a.config.variant = parse_cleaner_variant(a.variant);
  a.config.output = parse_cleaner_output(a.output);
  a.config.cell = parse_recurrent_cell(a.cell);
  a.options.run.max_seconds = a.minutes * 60.0;
  a.options.run.data = a.data;
  if (!ds.rig) fmt::print("{}: no rig, so no distance loss (L_dis)\n", a.data);
  const CleanerTrainResult r = train_cleaner(ds, a.group, a.config, a.options);
  fmt::print("{}: best validation MSE {:.6f} at epoch {} of {} (the raw input's {:.6f}), trained in {}\n", a.options.run.out,
             r.best_val_mse, r.best_epoch, r.epochs, r.raw_val_mse, format_duration(r.seconds));
  if (!(r.best_val_mse < r.raw_val_mse))
    fmt::print(stderr,
               "warning: {}: the best model is WORSE than the raw input on the validation set ({:.6f} against {:.6f}): "
               "cleaning with it makes a take worse. Train longer (--epochs, --patience), on more data, or check the data.\n",
               a.options.run.out, r.best_val_mse, r.raw_val_mse);
  return 0;
}

}  // namespace mograd
