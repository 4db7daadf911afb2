// The cleaner's data-parallel training step (train/models/cleaner_step.h): chunking the
// batch gives the gradient of the whole batch, and the bits do not depend on the threads.
#include <gtest/gtest.h>

#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"
#include "tests/support/fixed_cleaner_step.h"
#include "tests/support/module_support.h"
#include "tests/support/test_support.h"
#include "train/loop/data_parallel.h"
#include "train/models/cleaner_step.h"

namespace mograd {
namespace {

using test::error_of;

CleanerConfig small_config(double dropout) {
  CleanerConfig c{.channels = {"a", "b", "c"}, .hidden = 8, .dropout = dropout};
  return c;
}

struct StepResult {
  CleanerStepLoss loss;
  std::vector<std::vector<double>> grads;
};

// The fixed step (tests/support/fixed_cleaner_step.h) in this process, cut into `chunks`.
StepResult one_step(int chunks, double dropout) {
  const test::FixedCleanerStep step = test::fixed_cleaner_step(chunks, dropout);
  StepResult r{step.loss, {}};
  for (const Tensor& g : step.grads) {
    EXPECT_TRUE(g.defined());
    r.grads.push_back(g.defined() ? g.to_vector() : std::vector<double>{});
  }
  return r;
}

TEST(ChunkRange, CoversTheRowsInNearEqualParts) {
  EXPECT_EQ(chunk_range(7, 2, 0).begin, 0);
  EXPECT_EQ(chunk_range(7, 2, 0).end, 3);
  EXPECT_EQ(chunk_range(7, 2, 1).begin, 3);
  EXPECT_EQ(chunk_range(7, 2, 1).end, 7);
  EXPECT_EQ(chunk_range(1, 2, 0).size(), 0);  // fewer rows than chunks: an empty chunk
  EXPECT_NE(error_of([] { chunk_range(4, 2, 2); }).find("chunk 2 of 2"), std::string::npos);
}

TEST(CleanerStep, ChunksGiveTheWholeBatchsLossAndGradient) {
  const StepResult whole = one_step(1, 0.0), halves = one_step(2, 0.0), sevenths = one_step(7, 0.0);
  for (const StepResult* r : {&halves, &sevenths}) {
    EXPECT_NEAR(r->loss.total, whole.loss.total, 1e-6 * whole.loss.total);
    EXPECT_NEAR(r->loss.mse, whole.loss.mse, 1e-6 * whole.loss.mse);
    EXPECT_NEAR(r->loss.dis, whole.loss.dis, 1e-6 * whole.loss.dis);
    for (std::size_t i = 0; i < whole.grads.size(); ++i)
      for (std::size_t j = 0; j < whole.grads[i].size(); ++j)
        ASSERT_NEAR(r->grads[i][j], whole.grads[i][j], 1e-5 + 1e-4 * std::abs(whole.grads[i][j])) << i << "," << j;
  }
}

TEST(CleanerStep, SameBitsAtOneAndTwoThreads) {
  const int before = num_threads();
  set_num_threads(1);
  const StepResult one = one_step(2, 0.3);
  set_num_threads(2);
  const StepResult two = one_step(2, 0.3);
  set_num_threads(before);
  EXPECT_EQ(one.loss.total, two.loss.total);
  EXPECT_EQ(one.grads, two.grads);
}

TEST(CleanerStep, RejectsNoChunks) {
  Generator gen(1);
  Cleaner model(small_config(0.0), gen);
  EXPECT_NE(error_of([&] { CleanerStep(model, 0); }).find("at least 1"), std::string::npos);
}

}  // namespace
}  // namespace mograd
