// The thread-count knob and the parallel loop.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <thread>

#include "tensor/error.h"
#include "tensor/parallel.h"
#include "test_util.h"

namespace mograd {
namespace {

// Run by ctest twice: as part of the whole binary, and alone with MOGRAD_THREADS=1
// (tests/tensor/CMakeLists.txt), which must then be the count in force.
TEST(Threads, FollowMogradThreadsOrUseEveryCore) {
  const char* env = std::getenv("MOGRAD_THREADS");
  int expected = env ? std::atoi(env) : static_cast<int>(std::thread::hardware_concurrency());
  EXPECT_EQ(num_threads(), expected);
}

TEST(Threads, RejectsZero) { EXPECT_THROW(set_num_threads(0), Error); }

TEST(ParallelFor, CoversTheRangeOnceInPieces) {
  test::ThreadCount threads(2);
  std::vector<std::atomic<int>> hits(100000);
  parallel_for(static_cast<std::int64_t>(hits.size()), 1000, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) ++hits[i];
  });
  for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
}

TEST(ParallelFor, RethrowsAnExceptionFromAPiece) {
  test::ThreadCount threads(2);
  EXPECT_THROW(parallel_for(100000, 1000,
                            [&](std::int64_t b, std::int64_t) {
                              if (b > 0) throw Error("piece failed");
                            }),
               Error);
}

}  // namespace
}  // namespace mograd
