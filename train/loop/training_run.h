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
// All three are written atomically (a temporary file renamed over the old one), so an
// interrupted run leaves the previous versions whole.
//
// A snapshot's config gains run.best_val, run.best_epoch and run.seconds, which is how a
// resumed run knows where it stood.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "train/io/checkpoint.h"
#include "train/loop/progress.h"

namespace mograd {

struct TrainingRunOptions {
  std::string out;                 // the best checkpoint's path (ends in .h5)
  std::int64_t epochs = 10;        // at most this many epochs in total (resumed ones count)
  double max_seconds = 0.0;        // > 0: no epoch starts once this much wall time is spent
  std::int64_t patience = 0;       // > 0: stop after this many epochs without a better val_loss
  bool resume = false;             // continue from <out>.last.h5
  bool quiet = false;              // no progress output
};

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

  // A finished batch: updates the progress line (loss, frames/s, time left in the epoch).
  void batch_done(std::int64_t batch, std::int64_t batches, std::int64_t frames, double loss);

  // A finished epoch: writes the last checkpoint, the best one when val_loss improves on
  // every earlier epoch, and the log row, and prints the summary. True on a new best.
  bool epoch_done(const Metrics& train_metrics, double val_loss, Checkpoint snapshot);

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
  Progress progress_;
  std::optional<Checkpoint> resumed_;
  std::int64_t epoch_ = 0;
  double best_val_;
  std::int64_t best_epoch_ = 0;
  double seconds_before_ = 0.0;  // from the resumed run
  std::chrono::steady_clock::time_point start_, epoch_start_;
  std::int64_t epoch_frames_ = 0;
  std::vector<std::string> log_header_;
  std::vector<std::string> log_rows_;
};

}  // namespace mograd
