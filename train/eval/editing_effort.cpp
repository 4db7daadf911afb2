#include "train/eval/editing_effort.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "tensor/error.h"
#include "train/eval/bezier_fit.h"

namespace mograd {

double EditingEffort::points_per_channel() const {
  return channels ? static_cast<double>(control_points) / static_cast<double>(channels) : NAN;
}

void EditingEffort::add(const EditingEffort& o) {
  const double weight = channels + o.channels;
  if (weight > 0) mean_error = (mean_error * channels + o.mean_error * o.channels) / weight;
  frames += o.frames;
  channels += o.channels;
  control_points += o.control_points;
  max_error = std::max(max_error, o.max_error);
}

EditingEffort editing_effort(const Tensor& track, FrameGap edited, double tolerance) {
  if (track.rank() != 2 || track.dtype() != Dtype::f32)
    fail("[editing effort] expected a [T, C] float32 track, got {}", track.shape().str());
  const std::int64_t T = track.shape()[0], C = track.shape()[1];
  if (edited.begin < 0 || edited.end > T || edited.frames() < 1)
    fail("[editing effort] the edited frames {}..{} are not inside the track's {} frames", edited.begin, edited.end, T);
  EditingEffort e;
  e.frames = edited.frames();
  e.channels = C;
  const float* x = track.data<float>();
  std::vector<double> curve(static_cast<std::size_t>(edited.frames()));
  for (std::int64_t c = 0; c < C; ++c) {
    for (std::int64_t t = edited.begin; t < edited.end; ++t) curve[t - edited.begin] = x[t * C + c];
    const BezierFit fit = fit_bezier(curve, tolerance);
    e.control_points += fit.control_points;
    e.mean_error += fit.mean_error / static_cast<double>(C);
    e.max_error = std::max(e.max_error, fit.max_error);
  }
  return e;
}

}  // namespace mograd
