// Table 6.3's editing effort (train/eval/editing_effort.h): the channels of an edit fitted
// one by one, their control points summed, only the edited frames read.
#include <gtest/gtest.h>

#include <cmath>

#include "train/eval/editing_effort.h"

namespace mograd {
namespace {

TEST(EditingEffort, SumsTheChannelsOfTheEditedFramesOnly) {
  // Channel 0 held, channel 1 a ramp, channel 2 one cubic; frames outside [10, 50) are noise
  // that must not be read.
  const std::int64_t T = 60, C = 3;
  Tensor track = Tensor::zeros({T, C});
  float* x = track.data<float>();
  for (std::int64_t t = 0; t < T; ++t) {
    const bool edited = t >= 10 && t < 50;
    const double u = (t - 10) / 39.0, v = 1 - u;
    x[t * C + 0] = edited ? 0.25f : static_cast<float>(t % 2);
    x[t * C + 1] = edited ? static_cast<float>(0.1 + 0.02 * (t - 10)) : static_cast<float>(t % 3);
    x[t * C + 2] = edited ? static_cast<float>(3 * v * v * u * 0.9 - 3 * v * u * u * 0.3 + u * u * u * 0.5) : 5.0f;
  }
  const EditingEffort e = editing_effort(track, {10, 50});
  EXPECT_EQ(e.frames, 40);
  EXPECT_EQ(e.channels, 3);
  EXPECT_EQ(e.control_points, 1 + 2 + 4);
  EXPECT_LE(e.max_error, kBezierTolerance);
  EXPECT_NEAR(e.points_per_channel(), 7.0 / 3, 1e-12);

  EditingEffort pooled = e;
  pooled.add(e);
  EXPECT_EQ(pooled.control_points, 14);
  EXPECT_EQ(pooled.frames, 80);
  EXPECT_NEAR(pooled.mean_error, e.mean_error, 1e-15);
}

TEST(EditingEffort, RefusesFramesOutsideTheTrack) {
  const Tensor track = Tensor::zeros({20, 2});
  EXPECT_THROW(editing_effort(track, {15, 25}), std::exception);
  EXPECT_THROW(editing_effort(track, {5, 5}), std::exception);
}

}  // namespace
}  // namespace mograd
