#pragma once
// Table 6.3's editing effort (ch. 6.4.1): how much an animator would key to make an edit by
// hand, estimated as the thesis does — each channel's curve over the edited frames fitted on
// its own by cubic Bézier segments within a tolerance (train/eval/bezier_fit.h), the control
// points summed over the channels.
#include <cstdint>

#include "tensor/tensor.h"
#include "train/eval/gap_interpolation.h"

namespace mograd {

inline constexpr double kBezierTolerance = 0.01;  // the thesis's threshold, in weight units

struct EditingEffort {
  std::int64_t frames = 0, channels = 0, control_points = 0;
  double mean_error = 0;  // each channel's mean |fit − curve|, averaged over the channels
  double max_error = 0;   // over every channel and frame (at most the tolerance)
  double points_per_channel() const;
  void add(const EditingEffort& other);  // pooled: sums, and the error averaged over channels
};

// The effort of frames [edited.begin, edited.end) of `track` ([T, C] float32).
EditingEffort editing_effort(const Tensor& track, FrameGap edited, double tolerance = kBezierTolerance);

}  // namespace mograd
