#include "train/eval/gap_interpolation.h"

#include <algorithm>

#include "tensor/error.h"

namespace mograd {
namespace {

void check_gap(const Tensor& track, FrameGap gap, std::int64_t before, std::int64_t after, const char* what) {
  if (track.rank() != 2 || track.dtype() != Dtype::f32) fail("[{} gap fill] expects a [T, C] float32 track", what);
  const std::int64_t T = track.shape()[0];
  if (gap.begin < before || gap.end <= gap.begin || gap.end > T - after)
    fail("[{} gap fill] gap [{}, {}) of a {}-frame track needs {} kept frame(s) before it and {} after", what,
         gap.begin, gap.end, T, before, after);
}

// The least-squares slope (units per frame) of x[first .. first + n) of channel c.
double fitted_slope(const float* x, std::int64_t C, std::int64_t c, std::int64_t first, std::int64_t n) {
  const double mid = 0.5 * static_cast<double>(n - 1);
  double num = 0, den = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    num += (static_cast<double>(i) - mid) * x[(first + i) * C + c];
    den += (static_cast<double>(i) - mid) * (static_cast<double>(i) - mid);
  }
  return num / den;
}

// Fills [a, b) of every channel with curve(p0, p1, m0, m1, s), s ∈ (0, 1) the position
// between the kept frames a − 1 (s = 0) and b (s = 1), the slopes m in units per frame
// fitted over up to kCubicSlopeFrames kept frames at each edge.
template <class Curve>
Tensor fill(const Tensor& track, FrameGap gap, bool slopes, bool clamp, Curve curve) {
  Tensor out = track.clone();
  const std::int64_t T = track.shape()[0], C = track.shape()[1], a = gap.begin, b = gap.end;
  const std::int64_t before = std::min(kCubicSlopeFrames, a), after = std::min(kCubicSlopeFrames, T - b);
  const float* x = track.data<float>();
  float* y = out.data<float>();
  const double h = static_cast<double>(b - (a - 1));
  for (std::int64_t c = 0; c < C; ++c) {
    const double p0 = x[(a - 1) * C + c], p1 = x[b * C + c];
    const double m0 = slopes ? fitted_slope(x, C, c, a - before, before) : 0.0;
    const double m1 = slopes ? fitted_slope(x, C, c, b, after) : 0.0;
    for (std::int64_t t = a; t < b; ++t) {
      const double v = curve(p0, p1, m0 * h, m1 * h, static_cast<double>(t - (a - 1)) / h);
      y[t * C + c] = static_cast<float>(clamp ? std::clamp(v, 0.0, 1.0) : v);
    }
  }
  return out;
}

}  // namespace

Tensor linear_gap_fill(const Tensor& track, FrameGap gap) {
  check_gap(track, gap, 1, 1, "linear");
  return fill(track, gap, false, false, [](double p0, double p1, double, double, double s) { return p0 + s * (p1 - p0); });
}

Tensor cubic_gap_fill(const Tensor& track, FrameGap gap) {
  check_gap(track, gap, 2, 2, "cubic");
  // The Hermite basis; the slopes arrive scaled to the segment (m · h), as s runs over it.
  return fill(track, gap, true, true, [](double p0, double p1, double m0, double m1, double s) {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
  });
}

Tensor real_detail_gap_fill(const Tensor& track, FrameGap gap, const Tensor& donor, FrameGap donor_gap) {
  if (donor_gap.frames() != gap.frames() || donor.rank() != 2 || track.rank() != 2 || donor.shape()[1] != track.shape()[1])
    fail("[real detail gap fill] the donor's [{}, {}) is not a gap of a [T, C] track as long as [{}, {})", donor_gap.begin,
         donor_gap.end, gap.begin, gap.end);
  Tensor out = linear_gap_fill(track, gap);
  const Tensor donor_line = linear_gap_fill(donor, donor_gap);
  const std::int64_t C = track.shape()[1], shift = (donor_gap.begin - gap.begin) * C;
  const float *d = donor.data<float>(), *l = donor_line.data<float>();
  float* y = out.data<float>();
  for (std::int64_t k = gap.begin * C; k < gap.end * C; ++k)
    y[k] = std::clamp(y[k] + (d[k + shift] - l[k + shift]), 0.0f, 1.0f);
  return out;
}

}  // namespace mograd
