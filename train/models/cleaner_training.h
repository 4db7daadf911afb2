#pragma once
// Training the chapter 4 cleaner (`mograd train cleaner`).
//
// Windows of `window_seconds` (default 2 s, above the 1.7 s the thesis found best) cut from
// every sequence at its own frame rate, so a window holds round(window_seconds · fps) frames;
// windows of the same length are batched together (a batch shares T), the batches of all
// rates shuffled into one epoch. BPTT runs through the whole window, feedback loop
// included. Adam (lr 1e-3), dropout 0.3, gradient-norm clipping (mograd's addition: the loop
// makes the recurrence deep; off with clip_grad = 0). Validation (the val split, evaluation
// mode) measures the estimate's MSE over val windows; the best epoch's weights are kept.
#include <cstdint>
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/face/distance_map.h"
#include "train/loop/training_run.h"
#include "train/models/cleaner.h"
#include "train/models/cleaner_loss.h"

namespace mograd {

struct CleanerTrainOptions {
  double window_seconds = 2.0;
  double overlap = 0.5;                 // between consecutive windows of a sequence
  std::int64_t batch = 32;
  // Each batch is cut into this many chunks trained side by side (train/models/cleaner_step.h):
  // the results depend on it, not on the thread count.
  int chunks = 2;
  double lr = 1e-3;
  double clip_grad = 1.0;               // max gradient 2-norm, 0 = none
  std::int64_t max_batches_per_epoch = 0;  // 0 = every window once per epoch
  CleanerLossWeights loss;
  std::uint64_t seed = 1;
  TrainingRunOptions run;
};

// The sequences a cleaner trains or is tested on: those of `split` ("" = all) with a
// noisy track, and of `group` when that group exists in the data ("" = any group).
std::vector<Sequence> cleaner_sequences(const Dataset& ds, const std::string& split, const std::string& group);

struct CleanerTrainResult {
  double best_val_mse = 0;
  double raw_val_mse = 0;  // the validation windows' noisy input against clean: what to beat
  std::int64_t best_epoch = 0, epochs = 0;
  double seconds = 0;
};

// Trains on ds's train split (validating on val) and writes options.run.out (see
// train/loop/training_run.h for the files). `config.channels` must be ds.channels.
CleanerTrainResult train_cleaner(const Dataset& ds, const std::string& group, const CleanerConfig& config,
                                 const CleanerTrainOptions& options);

// The distances L_dis uses (the rig's "loss" distances over ds's channels), or an empty
// map when ds has no rig.
DistanceMap loss_distance_map(const Dataset& ds);

// A cleaner from a checkpoint written by train_cleaner, in evaluation mode.
std::shared_ptr<Cleaner> load_cleaner(const std::string& path, Generator& gen);
// The same, with the window length (s) it was trained on (its train.window_seconds; NaN when
// the checkpoint does not record one).
struct TrainedCleaner {
  std::shared_ptr<Cleaner> model;
  double window_s;
};
TrainedCleaner load_trained_cleaner(const std::string& path, Generator& gen);

}  // namespace mograd
