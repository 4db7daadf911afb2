#pragma once
// One training step's forward and backward pass of the cleaner, data-parallel over a fixed
// number of batch chunks (train/loop/data_parallel.h): what `mograd train cleaner` and
// `mograd bench cleaner` run. The feedback loop makes every frame a chain of small products
// ([B, 256]·[256, 512] at the thesis's shapes) that one thread runs best; two halves of the
// batch give two threads a whole step each.
#include <memory>

#include "tensor/random.h"
#include "train/loop/data_parallel.h"
#include "train/models/cleaner.h"
#include "train/models/cleaner_loss.h"

namespace mograd {

// The batch's loss terms: each the mean over the whole batch, as one chunk would give it.
struct CleanerStepLoss {
  double total = 0, mse = 0, der = 0, dis = 0;
};

class CleanerStep {
 public:
  // `chunks` ≥ 1 replicas of `model`; the bits of a step depend on it, not on the threads
  // or on the ranks (train/loop/ranks.h) the chunks are spread over.
  CleanerStep(Cleaner& model, int chunks, Ranks& ranks = mograd::ranks());

  // clean and noisy [T, B, M], dt [T, B, 1] (time-major, as Cleaner::forward). Adds the
  // gradients of the batch's loss into the model's .grad(); dropout in chunk c draws from a
  // generator seeded from `gen` (one draw per chunk, in chunk order).
  CleanerStepLoss backward(const Tensor& clean, const Tensor& noisy, const Tensor& dt, const DistanceMap& loss_distances,
                           const CleanerLossWeights& weights, Generator& gen);

 private:
  Cleaner& model_;
  std::vector<Generator> dropout_;  // chunk c's, reseeded every step; replica c keeps a pointer to it
  std::vector<std::shared_ptr<Cleaner>> replicas_;
  DataParallel parallel_;
};

}  // namespace mograd
