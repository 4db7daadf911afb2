// The one description of a value that is not finite in frames of channels
// (train/data/finite_frames.h), which the dataset, CSV and editor writers refuse with.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "train/data/finite_frames.h"

namespace mograd {
namespace {

TEST(FiniteFrames, NamesTheFrameAndTheChannel) {
  Tensor x = Tensor::zeros({4, 3});
  EXPECT_EQ(first_non_finite_frame(x, {"a", "b", "c"}), "");
  x.data<float>()[2 * 3 + 1] = INFINITY;
  x.data<float>()[3 * 3 + 0] = NAN;  // after the first: not reported
  EXPECT_EQ(first_non_finite_frame(x, {"a", "b", "c"}), "inf at frame 2, channel 1 (b)");
  EXPECT_EQ(first_non_finite_frame(x), "inf at frame 2, channel 1");  // no names known
  Tensor time = Tensor::zeros({5}, Dtype::f64);
  time.data<double>()[4] = NAN;
  EXPECT_EQ(first_non_finite_frame(time), "nan at frame 4");
}

TEST(FiniteFrames, OneFrame) {
  const std::vector<float> row{0.5f, -INFINITY};
  EXPECT_EQ(first_non_finite_in_frame(row, {"jawOpen", "mouthClose"}, 7), "-inf at frame 7, channel 1 (mouthClose)");
  EXPECT_EQ(first_non_finite_in_frame(std::vector<float>{1.0f}, {"jawOpen"}, 0), "");
}

}  // namespace
}  // namespace mograd
