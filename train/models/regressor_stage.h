#pragma once
// One training stage of a ch. 5 network (train/models/regressor_training.h has the four):
// Adam over the stage's trainable parameters, lr × 0.95 after 5 epochs without a better
// validation loss, shuffled batches of windows, and the bookkeeping of TrainingRun (budget,
// progress, best and last checkpoints, CSV log, --resume). At the end the module holds the
// best validation epoch's weights.
#include <functional>
#include <string>

#include "optim/optimizer.h"
#include "train/loop/training_run.h"
#include "train/models/regressor_windows.h"

namespace mograd {

struct ValidationResult {
  double loss = 0.0;  // what picks the best epoch
  Metrics parts;      // logged beside it (e.g. the loss's terms)
};

// A batch's loss: the sum backward runs on, and its terms by name (what the non-finite
// guard reports when one goes bad).
struct StageLoss {
  Var total;
  Metrics terms;
};
// Sums named terms in their order (the first plus the second, ...), keeping their values.
StageLoss loss_of(const std::vector<std::pair<std::string, Var>>& terms);

struct Stage {
  std::string name;         // "lower_face.regressor": the checkpoint's model name and file stem
  Module* module = nullptr; // what the stage's checkpoints hold (the whole group network)
  NamedParameters trainable;
  // Sets the training modes (BatchNorm statistics of frozen parts included).
  std::function<void()> train_mode;
  // The loss of one batch, recorded for backward.
  std::function<StageLoss(const GroupWindows& batch, Generator& gen)> loss;
  // The validation loss (called in no-grad mode, after module->eval()), and what else the
  // stage's log should show of the validation set.
  std::function<ValidationResult()> validate;
};

struct StageResult {
  double best_val = 0.0;
  std::int64_t best_epoch = 0, epochs = 0;
  double seconds = 0.0;
};

// `run.out` is the stage's best checkpoint. Fails when no epoch finished (a budget too
// small for even one).
StageResult fit_stage(const Stage& stage, const GroupWindows& train, std::int64_t batch, double lr,
                      const TrainingRunOptions& run, Generator& gen);

// The means of the values `batch_values` gives over `windows` in batches of `batch`
// (weighted by batch size).
std::vector<double> mean_over_batches(const GroupWindows& windows, std::int64_t batch,
                                      const std::function<std::vector<double>(const GroupWindows&)>& batch_values);

}  // namespace mograd
