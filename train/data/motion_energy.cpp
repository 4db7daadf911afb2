#include "train/data/motion_energy.h"

#include <algorithm>
#include <cmath>

namespace mograd {

void MotionEnergy::add(const Tensor& track, FrameGap gap, std::int64_t row) {
  const auto& shape = track.shape();
  const std::int64_t T = shape[shape.rank() - 2], C = shape[shape.rank() - 1];
  const float* x = track.data<float>() + row * T * C;
  velocity.resize(static_cast<std::size_t>(C), 0.0);
  acceleration.resize(static_cast<std::size_t>(C), 0.0);
  for (std::int64_t c = 0; c < C; ++c) {
    auto at = [&](std::int64_t t) { return static_cast<double>(x[t * C + c]); };
    for (std::int64_t t = gap.begin + 1; t < gap.end; ++t) velocity[c] += std::pow(at(t) - at(t - 1), 2);
    for (std::int64_t t = gap.begin + 1; t + 1 < gap.end; ++t)
      acceleration[c] += std::pow(at(t + 1) - 2 * at(t) + at(t - 1), 2);
  }
}

void MotionEnergy::add_erased(const Tensor& track, const Tensor& mask) {
  const std::int64_t B = track.shape()[0], T = track.shape()[1];
  const float* m = mask.data<float>();
  for (std::int64_t b = 0; b < B; ++b)
    for (std::int64_t t = 0; t < T;) {
      if (m[b * T + t] == 0.0f) {
        ++t;
        continue;
      }
      FrameGap run{t, t};
      while (run.end < T && m[b * T + run.end] != 0.0f) ++run.end;
      add(track, run, b);
      t = run.end;
    }
}

MotionRatio motion_ratio(const std::vector<double>& fill, const std::vector<double>& truth) {
  MotionRatio r;
  std::int64_t n = 0;
  for (std::size_t c = 0; c < truth.size() && c < fill.size(); ++c) {
    if (!(truth[c] > 0)) continue;
    const double ratio = std::sqrt(fill[c] / truth[c]);
    r.mean += ratio;
    r.log_error += std::abs(std::log(std::max(ratio, 1e-3)));
    ++n;
  }
  if (n == 0) return {NAN, NAN};
  return {r.mean / n, r.log_error / n};
}

}  // namespace mograd
