// Closure counting (train/eval/closure.h): frames below a threshold in the truth are the
// positives, and closures_by_length sorts them by the length of the run they belong to.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mograd
