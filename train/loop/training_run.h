#pragma once
// The bookkeeping every training shares, whatever the model: epochs under a budget,
// progress with loss and frames/s, the best-validation checkpoint, a last checkpoint to
// resume from, and a per-epoch CSV log — so that each model's trainer only says how to
// run a batch and how to validate.
//
// Files, for --out M.h5:
//   M.h5          the checkpoint of the epoch with the lowest validation loss so far
//   M.last.h5     the checkpoint of the last finished epoch (what --resume continues)
//   M.log.csv     one row per epoch: epoch, seconds (wall time since the start, across
//                 resumes), the trainer's metrics, val_loss, best (1 on a new best)
// Progress on stdout: on a terminal one batch line that redraws itself and a line per epoch;
// redirected to a file or a pipe, every batch's line and every epoch's, so that the file is
// the training's whole record (a terminal shows where it is; a log keeps where it went).
// All three are written atomically (a temporary file renamed over the old one), so an
// interrupted run leaves the previous versions whole.
//
// A snapshot's config gains run.best_val, run.best_epoch and run.seconds, which is how a
// resumed run knows where it stood.
//
// Two guards (the trainer calls them at its batch boundaries):
// - step_ok, between backward and the optimizer step: a non-finite loss term or gradient
//   stops the training with an error naming the epoch, the batch, the terms and the first
//   parameter whose gradient went bad (train/loop/nonfinite_guard.h), before anything is
//   written, so the checkpoints on disk stay those of the last good epoch; the error says
//   which epoch <out>.last.h5 holds, or that this run wrote none yet (a file left by an
//   earlier run is not called good). With
//   skip_nonfinite the batch is skipped instead (no step), counted in the epoch's summary;
//   more than kMaxSkippedInARow in a row still stop it.
// - batch_done returns false once SIGINT or SIGTERM asked to stop (train/loop/stop_signal.h):
//   the trainer ends the epoch there, and epoch_done saves it and throws Interrupted.
//
// Spread over ranks (train/loop/ranks.h), every rank runs the same loop on the same
// numbers; rank 0 alone writes the files. The decisions a rank could take alone — a signal
// that reached one, the time budget read from its clock — are agreed at the same points on
// every rank, so that no rank leaves the loop while another waits for it.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "optim/optimizer.h"
#include "train/io/checkpoint.h"
#include "train/loop/progress.h"
#include "train/loop/stop_signal.h"

namespace mograd {

struct TrainingRunOptions {
  std::string out;                 // the best checkpoint's path (ends in .h5)
  std::int64_t epochs = 10;        // at most this many epochs in total (resumed ones count)
  double max_seconds = 0.0;        // > 0: no epoch starts once this much wall time is spent
  std::int64_t patience = 0;       // > 0: stop after this many epochs without a better val_loss
  bool resume = false;             // continue from <out>.last.h5
  std::string data;                // the dataset's path, for the errors of a resume that does not fit it
  // The dataset's channels, for a model whose checkpoint does not name them (the regressor's
  // stages): saved as run.channels, and a resume whose run.channels differ (names or order)
  // is refused as eval refuses such a pairing. A checkpoint from before they were saved is
  // resumed unchecked.
  std::vector<std::string> channels;
  bool quiet = false;              // no progress output
  bool skip_nonfinite = false;     // skip a batch with a non-finite loss or gradient instead of stopping
};

// Skipped batches in a row that still stop a training: isolated ones are a bad window or a
// rare overflow, but this many in a row mean every batch fails (the data is broken, or the
// model diverged before its weights did), and skipping would only spin through the epochs
// without training while writing checkpoints that look alive.
inline constexpr std::int64_t kMaxSkippedInARow = 20;
// The help text of every `mograd train` command's --skip-nonfinite.
inline constexpr const char* kSkipNonfiniteHelp =
    "Skip a batch whose loss or gradient is NaN or Inf (no optimizer step; counted in the epoch's summary) instead of "
    "stopping; 20 in a row still stop";

using Metrics = std::vector<std::pair<std::string, double>>;

class TrainingRun {
 public:
  TrainingRun(std::string model, TrainingRunOptions options);

  // With resume: the last checkpoint, for the trainer to restore weights, optimizer and
  // generator from. Its epoch is the last finished one.
  const std::optional<Checkpoint>& resumed() const { return resumed_; }

  // Starts the next epoch; false once the epochs, the time budget or the patience are spent.
  bool next_epoch();
  std::int64_t epoch() const { return epoch_; }  // 1-based, the one running

  // Between backward and the optimizer step of batch `batch` (1-based; `step` names the step
  // when a batch has several, e.g. "D step"): true when the step may be taken; false when it
  // must be skipped (skip_nonfinite); throws otherwise. See the file's comment.
  bool step_ok(std::int64_t batch, const Metrics& terms, const NamedParameters& params, const std::string& step = "");

  // A finished (or skipped) batch: updates the progress line (loss, frames/s, time left in
  // the epoch). False when a signal asked to stop: the trainer ends the epoch after it.
  bool batch_done(std::int64_t batch, std::int64_t batches, std::int64_t frames, double loss);

  // A finished epoch: writes the last checkpoint, the best one when val_loss improves on
  // every earlier epoch, and the log row, and prints the summary. True on a new best.
  bool epoch_done(const Metrics& train_metrics, double val_loss, Checkpoint snapshot);
  // A validation loss the model must beat to be worth anything (the cleaner's: its raw
  // input's MSE), printed beside val_loss in every epoch's summary.
  void set_val_reference(std::string name, double value) { val_reference_ = {std::move(name), value}; }

  double best_val() const { return best_val_; }
  std::int64_t best_epoch() const { return best_epoch_; }
  double seconds() const;  // wall time, including the runs this one resumed
  Progress& progress() { return progress_; }
  const TrainingRunOptions& options() const { return options_; }

  static std::string last_path(const std::string& out);  // M.h5 → M.last.h5
  static std::string log_path(const std::string& out);   // M.h5 → M.log.csv

 private:
  void write_log() const;

  std::string model_;
  TrainingRunOptions options_;
  StopSignals stop_signals_;
  std::int64_t skipped_in_epoch_ = 0, skipped_in_a_row_ = 0, batches_in_epoch_ = 0, last_batch_ = 0;
  Progress progress_;
  std::optional<Checkpoint> resumed_;
  std::int64_t epoch_ = 0;
  double best_val_;
  std::optional<std::pair<std::string, double>> val_reference_;
  std::int64_t best_epoch_ = 0;
  double seconds_before_ = 0.0;  // from the resumed run
  std::int64_t epoch_on_disk_ = 0;  // the epoch <out>.last.h5 holds, resumed or written by this run; 0: none
  std::chrono::steady_clock::time_point start_, epoch_start_;
  std::int64_t epoch_frames_ = 0;
  std::vector<std::string> log_header_;
  std::vector<std::string> log_rows_;
};

}  // namespace mograd
