#pragma once
// How much a fill moves inside its gaps against the truth: the velocity and acceleration
// figures chapter 6's evaluation reports (train/eval/inpaint_eval.h) and its checkpoint
// selection reads (train/models/inpaint_training.h).
#include <cstdint>
#include <vector>

#include "tensor/tensor.h"
#include "train/data/frame_gap.h"

namespace mograd {

// Per-channel sums of squared velocity and acceleration strictly inside gaps.
struct MotionEnergy {
  std::vector<double> velocity, acceleration;  // [C]
  // `track` is [T, C] float32, or [B, T, C] with `row` the sequence the gap lies in.
  void add(const Tensor& track, FrameGap gap, std::int64_t row = 0);
  // Every erased run of every row of `track` [B, T, C] under `mask` [B, T, 1] (1 = erased).
  void add_erased(const Tensor& track, const Tensor& mask);
};

// fill / truth, per channel, over the channels the truth moves (others are left out).
struct MotionRatio {
  double mean = 0, log_error = 0;  // mean ratio; mean |log ratio| (ratios floored at 1e-3)
};
MotionRatio motion_ratio(const std::vector<double>& fill, const std::vector<double>& truth);

}  // namespace mograd
