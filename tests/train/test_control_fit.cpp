// fit_controls (train/models/control_fit.h): the frames it is given meet their control
// distances through the standard rig's nonlinear map with every weight kept in [0, 1], and
// the frames it is not given come back as they were.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tests/support/test_support.h"
#include "train/models/control_fit.h"
#include "train/models/editing_layout.h"

namespace mograd {
namespace {

constexpr std::int64_t kFrames = 6, kChannels = 34;

EditingLayout layout() {
  Sequence s;
  s.id = "rest";
  s.clean = test::random_tensor({8, kChannels}, 3, 0.0, 0.6, Dtype::f32);
  return make_editing_layout(standard_rig(), {s});
}

std::vector<std::int64_t> control_distances(const EditingLayout& l) {
  std::vector<std::int64_t> out;
  for (const GroupLayout& g : l.groups) out.insert(out.end(), g.controls.begin(), g.controls.end());
  return out;
}

// Every control of the frames flagged measures within 10 % of the way from `before` to its
// target (or 0.01 cm), every weight is in [0, 1], every other frame is the input's.
void expect_fitted(const EditingLayout& l, const Tensor& in, const Tensor& out, const Tensor& before, const Tensor& targets,
                   const std::vector<bool>& frames) {
  const Tensor got = l.measure(out);
  const std::int64_t D = targets.size(1);
  for (std::int64_t t = 0; t < kFrames; ++t) {
    for (std::int64_t c = 0; c < kChannels; ++c) {
      const float w = out.data<float>()[t * kChannels + c];
      ASSERT_TRUE(w >= 0.0f && w <= 1.0f) << "frame " << t << " channel " << c << ": " << w;
      if (!frames[t]) {
        ASSERT_EQ(w, in.data<float>()[t * kChannels + c]) << "frame " << t << " was not to be fitted";
      }
    }
    if (!frames[t]) continue;
    for (const std::int64_t d : control_distances(l)) {
      const double target = targets.data<float>()[t * D + d], was = before.data<float>()[t * D + d];
      EXPECT_NEAR(got.data<float>()[t * D + d], target, std::max(0.01, 0.1 * std::abs(target - was)))
          << "frame " << t << " " << l.distances[d];
    }
  }
}

TEST(ControlFit, TheFramesGivenMeetTheControlsOfAnotherFace) {
  const EditingLayout l = layout();
  const Tensor start = test::random_tensor({kFrames, kChannels}, 5, 0.0, 0.5, Dtype::f32);
  const Tensor other = test::random_tensor({kFrames, kChannels}, 6, 0.0, 0.5, Dtype::f32);
  const Tensor before = l.measure(start), targets = l.measure(other);  // reachable: `other` meets them
  const std::vector<bool> frames = {false, true, true, true, true, false};
  expect_fitted(l, start, fit_controls(l, start, before, targets, frames), before, targets, frames);
}

// From the neutral face every weight rests on its lower bound: the fit must let the ones the
// controls need move in while holding the others at 0.
TEST(ControlFit, WeightsAtTheirBoundMoveInOnlyWhereTheControlsNeedThem) {
  const EditingLayout l = layout();
  const Tensor neutral = Tensor::zeros({kFrames, kChannels});
  Tensor open = Tensor::zeros({kFrames, kChannels});
  const std::int64_t jaw = std::find(l.channels.begin(), l.channels.end(), "jawOpen") - l.channels.begin();
  ASSERT_LT(jaw, kChannels);
  for (std::int64_t t = 0; t < kFrames; ++t) open.data<float>()[t * kChannels + jaw] = 0.1f * static_cast<float>(t);
  const Tensor before = l.measure(neutral), targets = l.measure(open);
  const std::vector<bool> frames(kFrames, true);
  const Tensor fitted = fit_controls(l, neutral, before, targets, frames);
  expect_fitted(l, neutral, fitted, before, targets, frames);
  EXPECT_GT(fitted.data<float>()[5 * kChannels + jaw], 0.2f);  // the jaw opened: 0.5 asked
}

}  // namespace
}  // namespace mograd
