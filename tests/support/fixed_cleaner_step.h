#pragma once
// One training step of a fixed cleaner (3 channels, 8 hidden) on a fixed batch of 7 windows
// × 6 frames, cut into `chunks` and run on `ranks` (train/models/cleaner_step.h): what the
// chunking tests (tests/train/test_cleaner_step.cpp) and the ranks-in-threads tests
// (tests/dist/) compare across chunk, thread and rank counts.
#include <vector>

#include "tests/support/module_support.h"
#include "tests/support/test_support.h"
#include "train/models/cleaner_step.h"

namespace mograd::test {

struct FixedCleanerStep {
  CleanerStepLoss loss;
  std::vector<Tensor> grads;  // each parameter's, in order (undefined where it took no part)
};

inline FixedCleanerStep fixed_cleaner_step(int chunks, double dropout, Ranks& ranks = mograd::ranks()) {
  Generator init(5);
  Cleaner model(CleanerConfig{.channels = {"a", "b", "c"}, .hidden = 8, .dropout = dropout}, init);
  randomize_parameters(model, init, 0.3);  // the output layer starts at zero
  model.train();
  const Tensor noisy = random_tensor({6, 7, 3}, 11, 0.0, 1.0, Dtype::f32);
  const Tensor clean = random_tensor({6, 7, 3}, 12, 0.0, 1.0, Dtype::f32);
  const Tensor dt = Tensor::full({6, 7, 1}, 1.0 / 30.0);
  const DistanceMap distances = DistanceMap::linear(Tensor::zeros({6}), random_tensor({3, 6}, 13, -1.0, 1.0, Dtype::f32));
  CleanerStep step(model, chunks, ranks);
  Generator gen(9);
  FixedCleanerStep r;
  r.loss = step.backward(clean, noisy, dt, distances, {}, gen);
  for (auto& [name, p] : model.named_parameters()) r.grads.push_back(p.grad().defined() ? p.grad().value() : Tensor());
  return r;
}

}  // namespace mograd::test
