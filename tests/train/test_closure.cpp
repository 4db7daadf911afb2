// Closure counting (train/eval/closure.h): frames below a threshold in the truth are the
// positives, closures_by_length sorts them by the length of the run they belong to, and
// closure_onsets counts the closures that begin inside a mask.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "train/eval/closure.h"

namespace mograd {
namespace {

// A [T, 1] distance track: 0 (closed) on the listed frames, 1 cm elsewhere.
Tensor track(std::int64_t T, const std::vector<std::pair<std::int64_t, std::int64_t>>& closed) {
  Tensor d = Tensor::full({T, 1}, 1.0f);
  for (const auto& [begin, end] : closed)
    for (std::int64_t t = begin; t < end; ++t) d.data<float>()[t] = 0.0f;
  return d;
}

TEST(Closure, CountsKeptAndInventedClosuresFrameByFrame) {
  const Tensor truth = track(20, {{2, 6}}), method = track(20, {{4, 8}});
  const ClosureCounts c = count_closures(truth, method, 0, 0.5);
  EXPECT_EQ(c.true_pos, 2);   // frames 4, 5
  EXPECT_EQ(c.false_neg, 2);  // frames 2, 3
  EXPECT_EQ(c.false_pos, 2);  // frames 6, 7
  EXPECT_EQ(c.true_neg, 14);
  EXPECT_DOUBLE_EQ(c.tpr(), 0.5);
}

// Runs of 1, 4, 8 and 12 closed frames, one per bucket; a method that keeps only the closures
// of 6 frames or more (as smoothing would) keeps none of the short ones.
TEST(Closure, ByLengthPutsEachRunInItsBucket) {
  const Tensor truth = track(60, {{1, 2}, {5, 9}, {15, 23}, {30, 42}});
  const Tensor method = track(60, {{15, 23}, {30, 42}});
  const std::vector<ClosureCounts> by = closures_by_length(truth, method, 0, 0.5);
  ASSERT_EQ(by.size(), kClosureLengthBuckets);
  EXPECT_EQ(by[0].positives(), 1);
  EXPECT_EQ(by[1].positives(), 4);
  EXPECT_EQ(by[2].positives(), 8);
  EXPECT_EQ(by[3].positives(), 12);
  EXPECT_DOUBLE_EQ(by[0].tpr(), 0.0);
  EXPECT_DOUBLE_EQ(by[1].tpr(), 0.0);
  EXPECT_DOUBLE_EQ(by[2].tpr(), 1.0);
  EXPECT_DOUBLE_EQ(by[3].tpr(), 1.0);
  // A run that reaches the last frame is counted too.
  EXPECT_EQ(closures_by_length(track(10, {{7, 10}}), track(10, {}), 0, 0.5)[1].false_neg, 3);
}

// Only a closure that begins on a masked frame counts: one already closed on the frame before
// the mask began is the kept frames', and frame 0 has no frame before to be open on.
TEST(Closure, OnsetsCountOnlyClosuresBegunInsideTheMask) {
  const Tensor d = track(30, {{0, 3}, {8, 10}, {14, 18}, {24, 26}});
  std::vector<float> inside(30, 0.0f);
  for (std::int64_t t = 0; t < 16; ++t) inside[t] = 1.0f;  // frames 0..15: onsets at 8 and 14
  EXPECT_EQ(closure_onsets(d, 0, 0.5, inside), 2);
  std::fill(inside.begin(), inside.end(), 0.0f);
  for (std::int64_t t = 15; t < 30; ++t) inside[t] = 1.0f;  // 14..17 began before: only 24
  EXPECT_EQ(closure_onsets(d, 0, 0.5, inside), 1);
  EXPECT_EQ(closure_onsets(track(30, {}), 0, 0.5, inside), 0);
  EXPECT_THROW(closure_onsets(d, 0, 0.5, std::vector<float>(29, 1.0f)), std::exception);
}

}  // namespace
}  // namespace mograd
