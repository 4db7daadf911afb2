#include "train/eval/bezier_fit.h"

#include <algorithm>
#include <cmath>

#include "tensor/error.h"

namespace mograd {
namespace {

constexpr int kNewtonRounds = 8;
// Schneider reparametrises only fits already close: farther ones are split at once.
constexpr double kReparametriseWithin = 4.0;

BezierPoint operator+(BezierPoint a, BezierPoint b) { return {a.t + b.t, a.y + b.y}; }
BezierPoint operator-(BezierPoint a, BezierPoint b) { return {a.t - b.t, a.y - b.y}; }
BezierPoint operator*(double s, BezierPoint a) { return {s * a.t, s * a.y}; }
double dot(BezierPoint a, BezierPoint b) { return a.t * b.t + a.y * b.y; }
BezierPoint unit(BezierPoint a) {
  const double n = std::sqrt(dot(a, a));
  return {a.t / n, a.y / n};
}

BezierPoint point_at(const BezierSegment& s, double u) {
  const double v = 1 - u;
  return (v * v * v) * s.p[0] + (3 * v * v * u) * s.p[1] + (3 * v * u * u) * s.p[2] + (u * u * u) * s.p[3];
}
BezierPoint first_derivative(const BezierSegment& s, double u) {
  const double v = 1 - u;
  return (3 * v * v) * (s.p[1] - s.p[0]) + (6 * v * u) * (s.p[2] - s.p[1]) + (3 * u * u) * (s.p[3] - s.p[2]);
}
BezierPoint second_derivative(const BezierSegment& s, double u) {
  return (6 * (1 - u)) * (s.p[2] - 2.0 * s.p[1] + s.p[0]) + (6 * u) * (s.p[3] - 2.0 * s.p[2] + s.p[1]);
}

// The u with t(u) = t: t(u) is monotonic (the inner points' t lie between the ends'), so
// Newton's steps, kept inside a shrinking bracket, cannot miss it.
double parameter_of_time(const BezierSegment& s, double t) {
  const double t0 = s.p[0].t, t3 = s.p[3].t;
  double lo = 0, hi = 1, u = std::clamp((t - t0) / (t3 - t0), 0.0, 1.0);
  for (int i = 0; i < 60 && hi - lo > 1e-15; ++i) {
    const double f = point_at(s, u).t - t;
    if (std::abs(f) < 1e-12) break;
    (f > 0 ? hi : lo) = u;
    const double d = first_derivative(s, u).t;
    const double next = d > 0 ? u - f / d : lo - 1;
    u = next > lo && next < hi ? next : 0.5 * (lo + hi);
  }
  return u;
}

double segment_value(const BezierSegment& s, double t) {
  if (s.straight) {
    const double w = (t - s.p[0].t) / (s.p[3].t - s.p[0].t);
    return (1 - w) * s.p[0].y + w * s.p[3].y;
  }
  return point_at(s, parameter_of_time(s, t)).y;
}

BezierSegment straight_segment(BezierPoint a, BezierPoint b) {
  BezierSegment s;
  s.p = {a, a + (1.0 / 3) * (b - a), a + (2.0 / 3) * (b - a), b};
  s.straight = true;
  return s;
}

struct Worst {
  double error = 0;
  std::int64_t sample = 0;
};

class Fitter {
 public:
  Fitter(std::span<const double> y, double tolerance, std::vector<BezierSegment>& out)
      : y_(y), tolerance_(tolerance), out_(out) {}

  BezierPoint sample(std::int64_t i) const { return {static_cast<double>(i), y_[i]}; }

  // The curve's slope at the ends (second-order one-sided differences) and inside
  // (central differences), as unit vectors pointing forward in time.
  BezierPoint start_tangent() const {
    const double slope = y_.size() >= 3 ? (-3 * y_[0] + 4 * y_[1] - y_[2]) / 2 : y_[1] - y_[0];
    return unit({1, slope});
  }
  BezierPoint end_tangent() const {
    const std::size_t n = y_.size();
    const double slope = n >= 3 ? (3 * y_[n - 1] - 4 * y_[n - 2] + y_[n - 3]) / 2 : y_[n - 1] - y_[n - 2];
    return unit({1, slope});
  }
  BezierPoint inner_tangent(std::int64_t i) const { return unit({1, (y_[i + 1] - y_[i - 1]) / 2}); }

  // Samples first..last by segments; `ahead` leaves sample first along the curve, `behind`
  // points from sample last back along it (Schneider's t̂1 and t̂2).
  void fit(std::int64_t first, std::int64_t last, BezierPoint ahead, BezierPoint behind) {
    const BezierSegment chord = straight_segment(sample(first), sample(last));
    if (worst(chord, first, last).error <= tolerance_) {
      out_.push_back(chord);
      return;
    }
    std::vector<double> u = chord_lengths(first, last);
    BezierSegment cubic = least_squares(first, last, u, ahead, behind);
    Worst w = worst(cubic, first, last);
    for (int round = 0; round < kNewtonRounds && w.error > tolerance_ && w.error <= kReparametriseWithin * tolerance_;
         ++round) {
      reparametrise(cubic, first, u);
      cubic = least_squares(first, last, u, ahead, behind);
      w = worst(cubic, first, last);
    }
    if (w.error <= tolerance_) {
      out_.push_back(cubic);
      return;
    }
    const BezierPoint shared = inner_tangent(w.sample);
    fit(first, w.sample, ahead, -1.0 * shared);
    fit(w.sample, last, shared, behind);
  }

 private:
  // The largest vertical error over the samples strictly inside the segment (its ends are
  // samples), and where.
  Worst worst(const BezierSegment& s, std::int64_t first, std::int64_t last) const {
    Worst w{0, (first + last) / 2};
    for (std::int64_t i = first + 1; i < last; ++i) {
      const double e = std::abs(segment_value(s, static_cast<double>(i)) - y_[i]);
      if (e > w.error) w = {e, i};
    }
    return w;
  }

  std::vector<double> chord_lengths(std::int64_t first, std::int64_t last) const {
    std::vector<double> u{0.0};
    for (std::int64_t i = first + 1; i <= last; ++i) {
      const BezierPoint d = sample(i) - sample(i - 1);
      u.push_back(u.back() + std::sqrt(dot(d, d)));
    }
    for (double& v : u) v /= u.back();
    return u;
  }

  // The inner control points p0 + α1 t̂1 and p3 + α2 t̂2 minimising Σ |Q(u_i) − d_i|².
  BezierSegment least_squares(std::int64_t first, std::int64_t last, const std::vector<double>& u, BezierPoint ahead,
                              BezierPoint behind) const {
    const BezierPoint p0 = sample(first), p3 = sample(last);
    double c00 = 0, c01 = 0, c11 = 0, x0 = 0, x1 = 0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      const double v = 1 - u[i];
      const double b0 = v * v * v, b1 = 3 * v * v * u[i], b2 = 3 * v * u[i] * u[i], b3 = u[i] * u[i] * u[i];
      const BezierPoint a0 = b1 * ahead, a1 = b2 * behind;
      const BezierPoint rest = sample(first + static_cast<std::int64_t>(i)) - ((b0 + b1) * p0 + (b2 + b3) * p3);
      c00 += dot(a0, a0), c01 += dot(a0, a1), c11 += dot(a1, a1);
      x0 += dot(a0, rest), x1 += dot(a1, rest);
    }
    const double det = c00 * c11 - c01 * c01;
    double alpha1 = det != 0 ? (x0 * c11 - x1 * c01) / det : 0;
    double alpha2 = det != 0 ? (c00 * x1 - c01 * x0) / det : 0;
    const double span = std::sqrt(dot(p3 - p0, p3 - p0));
    if (!(alpha1 > 1e-6 * span) || !(alpha2 > 1e-6 * span)) alpha1 = alpha2 = span / 3;
    // Keep p1.t <= p2.t, so that t(u) stays monotonic.
    const double reach = alpha1 * ahead.t - alpha2 * behind.t, room = p3.t - p0.t;
    if (reach > room) alpha1 *= room / reach, alpha2 *= room / reach;
    BezierSegment s;
    s.p = {p0, p0 + alpha1 * ahead, p3 + alpha2 * behind, p3};
    return s;
  }

  // One Newton–Raphson step per sample towards the closest point of the curve.
  void reparametrise(const BezierSegment& s, std::int64_t first, std::vector<double>& u) const {
    for (std::size_t i = 0; i < u.size(); ++i) {
      const BezierPoint q = point_at(s, u[i]) - sample(first + static_cast<std::int64_t>(i));
      const BezierPoint d1 = first_derivative(s, u[i]), d2 = second_derivative(s, u[i]);
      const double denominator = dot(d1, d1) + dot(q, d2);
      if (denominator != 0) u[i] = std::clamp(u[i] - dot(q, d1) / denominator, 0.0, 1.0);
    }
  }

  std::span<const double> y_;
  double tolerance_;
  std::vector<BezierSegment>& out_;
};

const BezierSegment& segment_at(const std::vector<BezierSegment>& segments, double t) {
  if (segments.empty()) fail("[bezier] the fit of an empty curve has no value");
  const auto it = std::lower_bound(segments.begin(), segments.end(), t,
                                   [](const BezierSegment& s, double v) { return s.p[3].t < v; });
  if (t < segments.front().p[0].t || it == segments.end())
    fail("[bezier] frame {} is outside the fitted frames {}..{}", t, segments.front().p[0].t, segments.back().p[3].t);
  return *it;
}

}  // namespace

double BezierFit::value_at(double t) const {
  const BezierSegment& s = segment_at(segments, t);
  return flat ? s.p[0].y : segment_value(s, t);
}

BezierFit fit_bezier(std::span<const double> y, double tolerance) {
  if (!(tolerance > 0)) fail("[bezier] the tolerance must be positive, got {}", tolerance);
  BezierFit fit;
  const auto n = static_cast<std::int64_t>(y.size());
  if (n == 0) return fit;
  const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
  if (*hi - *lo <= 2 * tolerance) {
    const double held = 0.5 * (*lo + *hi);
    fit.segments.push_back(straight_segment({0, held}, {static_cast<double>(n - 1), held}));
    fit.flat = true;
    fit.control_points = 1;
  } else {
    Fitter fitter(y, tolerance, fit.segments);
    fitter.fit(0, n - 1, fitter.start_tangent(), -1.0 * fitter.end_tangent());
    fit.control_points = 1;
    for (const BezierSegment& s : fit.segments) fit.control_points += s.straight ? 1 : 3;
  }
  double sum = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const double e = std::abs(fit.value_at(static_cast<double>(i)) - y[i]);
    sum += e;
    fit.max_error = std::max(fit.max_error, e);
  }
  fit.mean_error = sum / static_cast<double>(n);
  return fit;
}

}  // namespace mograd
