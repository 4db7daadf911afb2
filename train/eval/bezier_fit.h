#pragma once
// Fitting one animation curve — a value per frame — with a piecewise cubic Bézier curve, to
// count what an animator would have to key (Table 6.3's editing effort, ch. 6.4.1).
//
// The algorithm is Schneider's (An algorithm for automatically fitting digitized curves,
// Graphics Gems, 1990) on the points (t, y), t the frame index:
//   1. tangents at the ends from second-order one-sided differences;
//   2. chord-length parameters u_i, the two inner control points along the end tangents by
//      least squares (Wu–Barsky's third of the chord when the system is degenerate);
//   3. if the largest error is within 4 × tolerance, up to 8 rounds of Newton–Raphson
//      reparametrisation (u_i → the closest point of the curve to sample i) and a new fit;
//   4. still too far: split at the sample of largest error, with the central difference as
//      the tangent both sides share, and fit each half the same way.
// Before a cubic, a segment tries its chord: a straight piece is drawn with its two ends.
//
// The error is vertical — |curve(t_i) − y_i| at each sample's own frame, which is what a
// frame of the animation shows — and every sample is within the tolerance. The inner
// control points' t are kept between the ends' (scaled back when least squares put them
// past each other), so t(u) is monotonic and the curve a function of time.
//
// Control points: ends are shared between consecutive segments, so a fit needs
// 1 + Σ (1 per straight segment, 3 per cubic one); a curve that stays within the tolerance
// of one value needs 1 (a single key holds it), and no sample needs none.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace mograd {

struct BezierPoint {
  double t = 0, y = 0;
};

struct BezierSegment {
  std::array<BezierPoint, 4> p;  // p[0] and p[3] lie on the curve
  bool straight = false;         // p[1], p[2] on the chord at its thirds: drawn with two points
};

struct BezierFit {
  std::vector<BezierSegment> segments;  // consecutive in t, covering frames 0..n−1
  bool flat = false;                    // one held value, p[0].y of the one segment
  std::int64_t control_points = 0;
  double max_error = 0, mean_error = 0;  // vertical, over the samples

  // The curve's value at frame t (inside [0, n − 1]).
  double value_at(double t) const;
};

// Fits `y` (the curve's value at frames 0, 1, …) within `tolerance` (> 0) at every sample.
BezierFit fit_bezier(std::span<const double> y, double tolerance);

}  // namespace mograd
