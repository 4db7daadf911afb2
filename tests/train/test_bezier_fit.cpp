// Schneider's curve fitting (train/eval/bezier_fit.h): the control points it needs for
// curves whose answer is known, and the tolerance at every sample.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tensor/random.h"
#include "train/eval/bezier_fit.h"

namespace mograd {
namespace {

// Every sample within the tolerance, checked on the fit's own curve.
void expect_within(const BezierFit& fit, const std::vector<double>& y, double tolerance) {
  for (std::size_t i = 0; i < y.size(); ++i)
    EXPECT_LE(std::abs(fit.value_at(static_cast<double>(i)) - y[i]), tolerance + 1e-12) << "frame " << i;
  EXPECT_LE(fit.max_error, tolerance + 1e-12);
  EXPECT_LE(fit.mean_error, fit.max_error);
}

// y(t) of the cubic Bézier with control values q at t = 0, n/3, 2n/3, n: a cubic
// polynomial in t, so one cubic segment fits it exactly.
std::vector<double> one_cubic(int frames, double q0, double q1, double q2, double q3) {
  std::vector<double> y;
  for (int i = 0; i < frames; ++i) {
    const double u = i / double(frames - 1), v = 1 - u;
    y.push_back(v * v * v * q0 + 3 * v * v * u * q1 + 3 * v * u * u * q2 + u * u * u * q3);
  }
  return y;
}

TEST(BezierFit, StraightLineNeedsTwoPoints) {
  std::vector<double> y;
  for (int i = 0; i < 50; ++i) y.push_back(0.1 + 0.015 * i);
  const BezierFit fit = fit_bezier(y, 0.01);
  EXPECT_EQ(fit.control_points, 2);
  ASSERT_EQ(fit.segments.size(), 1u);
  EXPECT_TRUE(fit.segments[0].straight);
  EXPECT_LT(fit.max_error, 1e-9);
  expect_within(fit, y, 0.01);
}

TEST(BezierFit, OneCubicNeedsFourPoints) {
  const std::vector<double> y = one_cubic(60, 0.0, 0.9, -0.3, 0.5);
  const BezierFit fit = fit_bezier(y, 0.01);
  EXPECT_EQ(fit.control_points, 4);
  ASSERT_EQ(fit.segments.size(), 1u);
  EXPECT_FALSE(fit.segments[0].straight);
  expect_within(fit, y, 0.01);
  // Near-exact, not merely within the tolerance: the fit found the cubic itself.
  EXPECT_LT(fit.max_error, 1e-3);
}

TEST(BezierFit, HeldValueNeedsOneKey) {
  std::vector<double> y(40, 0.3);
  y[17] = 0.31;  // within the tolerance of the held value
  const BezierFit fit = fit_bezier(y, 0.01);
  EXPECT_EQ(fit.control_points, 1);
  EXPECT_TRUE(fit.flat);
  expect_within(fit, y, 0.01);
}

TEST(BezierFit, ComplexAndNoisyCurvesNeedMorePointsAndStayWithinTolerance) {
  // Speech-like motion: several openings of the jaw over 4 s at 25 fps.
  std::vector<double> smooth, noisy;
  Generator gen(3);
  for (int i = 0; i < 100; ++i) {
    const double t = i / 25.0;
    smooth.push_back(0.4 + 0.3 * std::sin(2 * M_PI * 1.3 * t) * std::sin(2 * M_PI * 0.4 * t));
    noisy.push_back(smooth.back() + 0.02 * gen.normal());
  }
  const BezierFit s = fit_bezier(smooth, 0.01), n = fit_bezier(noisy, 0.01);
  expect_within(s, smooth, 0.01);
  expect_within(n, noisy, 0.01);
  EXPECT_GT(s.control_points, 4);
  EXPECT_GT(n.control_points, s.control_points);
  // A fit is worth it: a slow motion (three half-cycles over 100 frames) needs far fewer
  // points than frames.
  std::vector<double> slow;
  for (int i = 0; i < 100; ++i) slow.push_back(0.5 + 0.4 * std::sin(2 * M_PI * 1.5 * i / 99.0));
  const BezierFit f = fit_bezier(slow, 0.01);
  expect_within(f, slow, 0.01);
  EXPECT_LT(f.control_points, 50);
  // A tighter tolerance needs more points, a looser one fewer.
  EXPECT_GT(fit_bezier(smooth, 0.002).control_points, s.control_points);
  EXPECT_LT(fit_bezier(smooth, 0.05).control_points, s.control_points);
}

TEST(BezierFit, StepNeedsSplitting) {
  // A blink: open, shut within two frames, open again.
  std::vector<double> y(30, 0.0);
  for (int i = 12; i < 16; ++i) y[i] = 1.0;
  const BezierFit fit = fit_bezier(y, 0.01);
  expect_within(fit, y, 0.01);
  EXPECT_GE(fit.segments.size(), 3u);
}

TEST(BezierFit, DegenerateLengths) {
  EXPECT_EQ(fit_bezier(std::vector<double>{}, 0.01).control_points, 0);
  const std::vector<double> one{0.7};
  const BezierFit f1 = fit_bezier(one, 0.01);
  EXPECT_EQ(f1.control_points, 1);
  EXPECT_DOUBLE_EQ(f1.value_at(0), 0.7);

  const std::vector<double> two{0.1, 0.6};
  const BezierFit f2 = fit_bezier(two, 0.01);
  EXPECT_EQ(f2.control_points, 2);
  expect_within(f2, two, 0.01);

  const std::vector<double> line3{0.1, 0.3, 0.5}, bent3{0.1, 0.9, 0.2};
  const BezierFit f3 = fit_bezier(line3, 0.01);
  EXPECT_EQ(f3.control_points, 2);
  expect_within(f3, line3, 0.01);
  const BezierFit b3 = fit_bezier(bent3, 0.01);
  EXPECT_GE(b3.control_points, 3);
  EXPECT_LE(b3.control_points, 4);
  expect_within(b3, bent3, 0.01);
}

TEST(BezierFit, RefusesNonPositiveToleranceAndFramesOutside) {
  const std::vector<double> y{0.1, 0.6, 0.2};
  EXPECT_THROW(fit_bezier(y, 0.0), std::exception);
  const BezierFit fit = fit_bezier(y, 0.01);
  EXPECT_THROW(fit.value_at(2.5), std::exception);
  EXPECT_THROW(fit.value_at(-0.5), std::exception);
}

}  // namespace
}  // namespace mograd
