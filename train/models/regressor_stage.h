#pragma once
// One training stage of a ch. 5 network (train/models/regressor_training.h has the four):
// Adam over the stage's trainable parameters, lr × 0.95 after 5 epochs without a better
// validation loss, shuffled batches of windows, and the bookkeeping of TrainingRun (budget,
// progress, best and last checkpoints, CSV log, --resume). At the end the module holds the
// best validation epoch's weights.
//
// Each batch is cut into the stage's chunks (`mograd train regressor --chunks`, default 1),
// run on replicas of the module by train/loop/data_parallel.h with per-chunk buffers: each
// chunk's BatchNorm normalises with its own rows' statistics, the running statistics become
// the mean of the chunks' updates, the gradients are summed in chunk order. The chunk count,
// not the thread or rank count, decides the bits: `mpirun -np N` with --chunks K (K >= N)
// equals one process with --chunks K. Random inputs (stage 2's noise) are drawn for the whole
// batch before it is cut, so that the generator's sequence does not depend on the chunks.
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
  // A batch's inputs as the loss sees them (stage 2 salts the controls); null: the batch.
  std::function<GroupWindows(const GroupWindows& batch, Generator& gen)> inputs;
  // The loss of a chunk of the inputs through `net`, a replica of `module` (its parameters,
  // not module's, are the ones to penalise), recorded for backward; its terms are named
  // `terms`, in that order.
  std::function<StageLoss(Module& net, const GroupWindows& chunk)> loss;
  std::vector<std::string> terms;
  // One per chunk: modules of `module`'s architecture (their weights are overwritten).
  std::vector<std::shared_ptr<Module>> replicas;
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
// max_batches > 0 trains at most that many of an epoch's shuffled batches.
StageResult fit_stage(const Stage& stage, const GroupWindows& train, std::int64_t batch, std::int64_t max_batches,
                      double lr, const TrainingRunOptions& run, Generator& gen);

// The means of the values `batch_values` gives over `windows` in batches of `batch`
// (weighted by batch size).
std::vector<double> mean_over_batches(const GroupWindows& windows, std::int64_t batch,
                                      const std::function<std::vector<double>(const GroupWindows&)>& batch_values);

}  // namespace mograd
