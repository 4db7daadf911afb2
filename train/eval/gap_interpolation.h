#pragma once
// The interpolation baselines of chapter 6's gap filling: an erased run of frames [a, b) of
// a [T, C] track is filled from the frames kept either side, channel by channel.
//   linear  the straight line from frame a − 1 to frame b;
//   cubic   the boundary-constrained cubic: the Hermite segment between the same two
//           frames whose end slopes are the kept motion's velocity at each edge, fitted by
//           least squares over up to kCubicSlopeFrames kept frames (a one-frame difference
//           would carry the tracker's jitter into a slope the whole gap is scaled by), and
//           clamped to the weights' range [0, 1], so the fill leaves and rejoins the motion
//           smoothly and stays a pose;
//   real detail over linear   the linear fill plus what another stretch of real motion (the
//           donor, as long as the gap) adds to its own linear interpolation, clamped to [0, 1]:
//           a fill with real motion's blinks, closures and speeds by construction, placed
//           without knowing when the truth's fall. What it costs over linear's gap MSE is the
//           price of life a fill that cannot read the timing pays (docs/inpainting.md).
// Both need the kept frames they read: 1 ≤ a < b < T for linear, 2 ≤ a < b ≤ T − 2 for cubic;
// other gaps are an error. Frames outside the gap are returned unchanged.
#include <cstdint>

#include "tensor/tensor.h"
#include "train/data/frame_gap.h"

namespace mograd {

inline constexpr std::int64_t kCubicSlopeFrames = 5;

Tensor linear_gap_fill(const Tensor& track, FrameGap gap);  // [T, C] float32 -> [T, C]
Tensor cubic_gap_fill(const Tensor& track, FrameGap gap);
// `donor_gap` of `donor` ([T', C] float32, as many channels) is as long as `gap` and has a kept
// frame either side.
Tensor real_detail_gap_fill(const Tensor& track, FrameGap gap, const Tensor& donor, FrameGap donor_gap);

}  // namespace mograd
