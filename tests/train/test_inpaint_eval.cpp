// The gap-filling baselines and statistics of `mograd eval inpaint` against hand values.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "tensor/error.h"
#include "train/eval/gap_interpolation.h"
#include "train/eval/inpaint_eval.h"

namespace mograd {
namespace {

// One channel: x[t] = values[t].
Tensor track(const std::vector<double>& values) {
  return Tensor::from(values, {static_cast<std::int64_t>(values.size()), 1});
}

TEST(GapInterpolation, LinearJoinsTheKeptFramesAndLeavesTheRest) {
  const Tensor x = track({0, 1, 9, 9, 9, 5, 6});
  const Tensor y = linear_gap_fill(x, {2, 5});  // from x[1] = 1 to x[5] = 5 over 4 steps
  EXPECT_EQ(y.to_vector(), (std::vector<double>{0, 1, 2, 3, 4, 5, 6}));
}

TEST(GapInterpolation, CubicMatchesHandValuesAndItsBoundarySlopes) {
  // Kept: x[0] = 0, x[1] = 0.1 (slope 0.1 in), x[5] = 0.1, x[6] = 0.1 (slope 0 out); h = 4.
  const Tensor x = track({0, 0.1, 0.7, 0.7, 0.7, 0.1, 0.1});
  const Tensor y = cubic_gap_fill(x, {2, 5});
  // H(s) = h00·0.1 + h10·(0.1·4) + h01·0.1 + h11·0 = 0.1 + 0.4(s³ − 2s² + s) at s = 1/4, 1/2, 3/4.
  for (int k = 1; k <= 3; ++k) {
    const double s = k / 4.0;
    EXPECT_NEAR(y.at({1 + k, 0}), 0.1 + 0.4 * (s * s * s - 2 * s * s + s), 1e-6);
  }
  // A line through the kept frames is reproduced: its slopes are the boundary slopes.
  const Tensor ramp = track({0, 0.1, 0, 0, 0, 0.5, 0.6});
  const Tensor r = cubic_gap_fill(ramp, {2, 5});
  for (int t = 2; t < 5; ++t) EXPECT_NEAR(r.at({t, 0}), 0.1 * t, 1e-6);
}

TEST(GapInterpolation, CubicSlopesAreFittedOverSeveralFramesAndTheFillClamped) {
  // A slow rise whose last kept frame jitters down: the one-frame difference would point
  // the fill downwards; the slope over five frames keeps it rising.
  const Tensor x = track({0.10, 0.12, 0.14, 0.16, 0.13, 0, 0, 0, 0, 0.30, 0.32, 0.34, 0.36, 0.38});
  const Tensor y = cubic_gap_fill(x, {5, 9});
  EXPECT_GT(y.at({5, 0}), x.at({4, 0}));
  // A fast rise into a long gap overshoots the range unclamped: the fill stays in [0, 1].
  std::vector<double> fast(40, 0.9);
  for (int t = 0; t < 6; ++t) fast[t] = 0.5 + 0.08 * t;
  const Tensor z = cubic_gap_fill(track(fast), {6, 34});
  for (int t = 6; t < 34; ++t) EXPECT_LE(z.at({t, 0}), 1.0f);
  EXPECT_EQ(z.at({10, 0}), 1.0f);  // it would be above 1, so it is on the edge
}

TEST(GapInterpolation, GapsWithoutKeptFramesAreErrors) {
  const Tensor x = track({0, 1, 2, 3, 4});
  EXPECT_THROW(cubic_gap_fill(x, {1, 3}), Error);
  EXPECT_THROW(cubic_gap_fill(x, {2, 4}), Error);
  EXPECT_THROW(linear_gap_fill(x, {0, 2}), Error);
  EXPECT_NO_THROW(linear_gap_fill(x, {1, 4}));
}

TEST(GapInterpolation, RealDetailIsTheDonorsDepartureFromItsLineOverTheLineClamped) {
  const Tensor x = track({0, 0.2, 9, 9, 9, 0.6, 0.7});  // the line through the gap: 0.3, 0.4, 0.5
  // The donor's stretch [1, 4) between its kept 0.1 and 0.5: line 0.2, 0.3, 0.4, detail 0.8, −0.1, −0.2.
  const Tensor donor = track({0.1, 1.0, 0.2, 0.2, 0.5});
  const Tensor y = real_detail_gap_fill(x, {2, 5}, donor, {1, 4});
  const std::vector<double> expected{0, 0.2, 1.0 /* 1.1 clamped */, 0.3, 0.3, 0.6, 0.7};
  for (std::int64_t t = 0; t < 7; ++t) EXPECT_NEAR(y.at({t, 0}), expected[t], 1e-6) << "frame " << t;
  EXPECT_THROW(real_detail_gap_fill(x, {2, 5}, donor, {1, 3}), Error);  // not as long as the gap
  EXPECT_THROW(real_detail_gap_fill(x, {2, 5}, donor, {2, 5}), Error);  // no kept frame after it
}

// Donors are read from the donor takes only, reproducibly, and a donor take too short for
// the gap gives no fill at all rather than a shorter one.
TEST(GapInterpolation, RealDetailDonorsAreDrawnFromTheDonorTakes) {
  Sequence test, donor, short_take;
  test.clean = track(std::vector<double>(200, 0.5));
  donor.clean = track(std::vector<double>(120, 0.0));
  for (std::int64_t t = 0; t < 120; ++t) donor.clean.data<float>()[t] = (t % 2) ? 0.5f : 0.0f;  // a zig-zag
  short_take.clean = Tensor::zeros({30, 1});
  test.fps = donor.fps = short_take.fps = 25;
  const std::vector<GapCase> cases = place_gaps({test}, 200, 75, 3, 3);
  std::vector<Tensor> truth;
  for (const GapCase& c : cases) truth.push_back(window_truth({test}, c, 200));
  const std::vector<Tensor> a = real_detail_gap_fills({short_take, donor}, cases, truth, 5);
  const std::vector<Tensor> b = real_detail_gap_fills({short_take, donor}, cases, truth, 5);
  ASSERT_EQ(a.size(), cases.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].to_vector(), b[i].to_vector());
    // Over the test's flat 0.5, a zig-zag between 0 and 0.5 departs from its own line by 0.25 on average.
    EXPECT_GT(mean_gap_difference({cases[i]}, {a[i]}, {truth[i]}), 0.1);
  }
  EXPECT_TRUE(real_detail_gap_fills({short_take}, cases, truth, 5).empty());
}

TEST(MotionStatistics, ConstantFillHasZeroRatiosAndTheTruthOne) {
  const Tensor truth = track({0, 1, 3, 2, 5, 4, 8, 6, 7, 9});
  const Tensor constant = track({0, 1, 1, 1, 1, 1, 1, 1, 7, 9});
  const Tensor line = linear_gap_fill(truth, {2, 8});
  const FrameGap gap{2, 8};
  MotionEnergy t, c, l;
  t.add(truth, gap);
  c.add(constant, gap);
  l.add(line, gap);
  EXPECT_DOUBLE_EQ(motion_ratio(t.velocity, t.velocity).mean, 1.0);
  EXPECT_DOUBLE_EQ(motion_ratio(t.acceleration, t.acceleration).log_error, 0.0);
  EXPECT_DOUBLE_EQ(motion_ratio(c.velocity, t.velocity).mean, 0.0);
  EXPECT_NEAR(motion_ratio(c.velocity, t.velocity).log_error, -std::log(1e-3), 1e-12);  // floored
  EXPECT_GT(motion_ratio(l.velocity, t.velocity).mean, 0.0);
  EXPECT_NEAR(motion_ratio(l.acceleration, t.acceleration).mean, 0.0, 1e-6);  // a line does not accelerate
}

TEST(MotionStatistics, ErasedRunsOfABatchAddAsTheirGapsDo) {
  // Two rows of one channel: row 0 erases frames 1-3 and 6-7, row 1 frames 4-7 (to the end).
  const std::vector<double> rows = {0, 2, 5, 1, 4, 4, 9, 3, 1, 1, 1, 1, 0, 6, 2, 8};
  const Tensor batch = Tensor::from(rows, {2, 8, 1});
  const Tensor mask = Tensor::from(std::vector<double>{0, 1, 1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1}, {2, 8, 1});
  MotionEnergy erased, by_gap;
  erased.add_erased(batch, mask);
  by_gap.add(batch, {1, 4}, 0);
  by_gap.add(batch, {6, 8}, 0);
  by_gap.add(batch, {4, 8}, 1);
  EXPECT_EQ(erased.velocity, by_gap.velocity);
  EXPECT_EQ(erased.acceleration, by_gap.acceleration);
  // Row 0: (5−2)² + (1−5)² + (3−9)²; row 1: (6−0)² + (2−6)² + (8−2)². No step crosses a kept frame.
  EXPECT_DOUBLE_EQ(erased.velocity[0], 9 + 16 + 36 + 36 + 16 + 36);
}
TEST(MotionStatistics, GapsArePlacedReproduciblyWithKeptFramesEitherSide) {
  Sequence s;
  s.clean = Tensor::zeros({450, 2});
  s.fps = 25;
  const std::vector<GapCase> a = place_gaps({s}, 200, 75, 3), b = place_gaps({s}, 200, 75, 3);
  ASSERT_EQ(a.size(), 2u);  // non-overlapping 200-frame windows
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].gap.begin, b[i].gap.begin);
    EXPECT_EQ(a[i].gap.frames(), 75);
    EXPECT_GE(a[i].gap.begin, 2);
    EXPECT_LE(a[i].gap.end, 198);
  }
  EXPECT_THROW(place_gaps({s}, 50, 48, 3), Error);
}
TEST(MotionStatistics, SeveralGapsPerWindowAreEachPlacedOnTheirOwn) {
  Sequence s;
  s.clean = Tensor::zeros({450, 2});
  s.fps = 25;
  const std::vector<GapCase> cases = place_gaps({s}, 200, 75, 3, 4);
  ASSERT_EQ(cases.size(), 8u);  // two windows, four gaps each
  std::set<std::int64_t> starts;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(cases[i].window.start, cases[i / 4 * 4].window.start);
    EXPECT_GE(cases[i].gap.begin, 2);
    EXPECT_LE(cases[i].gap.end, 198);
    starts.insert(cases[i].window.start * 1000 + cases[i].gap.begin);
  }
  EXPECT_NE(cases[0].window.start, cases[4].window.start);
  EXPECT_GT(starts.size(), 4u);  // not one start repeated: each gap draws its own
  EXPECT_THROW(place_gaps({s}, 200, 75, 3, 0), Error);
}

// Diversity reads the gaps alone: fills that agree inside them differ by 0 whatever lies
// outside, and a fill that departs by 0.3 on one channel of two, on every gap frame, by 0.15.
TEST(GapDiversity, TheMeanDifferenceIsOverTheGapsFramesAndChannelsOnly) {
  const std::vector<GapCase> cases{{{0, 0}, {2, 5}}, {{0, 0}, {1, 3}}};
  std::vector<Tensor> a, b;
  for (int i = 0; i < 2; ++i) {
    a.push_back(Tensor::from(std::vector<double>(14, 0.5), {7, 2}));
    b.push_back(a.back().clone());
    b.back().data<float>()[0] = 0.9f;  // frame 0: outside both gaps
  }
  EXPECT_EQ(mean_gap_difference(cases, a, b), 0.0);
  for (int i = 0; i < 2; ++i)
    for (std::int64_t t = cases[i].gap.begin; t < cases[i].gap.end; ++t) b[i].data<float>()[t * 2] = 0.8f;
  EXPECT_NEAR(mean_gap_difference(cases, a, b), 0.15, 1e-6);
  EXPECT_THROW(mean_gap_difference(cases, a, {b[0]}), Error);
}

}  // namespace
}  // namespace mograd
