// tensor/allocation_limit.h: the bound loaders build models under.
#include <gtest/gtest.h>

#include <thread>

#include "tensor/allocation_limit.h"
#include "tensor/error.h"
#include "tensor/tensor.h"

namespace mograd {
namespace {

constexpr std::size_t kObject = AllocationLimit::kPerTensorBytes;

TEST(AllocationLimit, CountsTensorStorageAndRefusesTheAllocationPastIt) {
  AllocationLimit limit(1000 * sizeof(float) + 2 * kObject, "a test model");  // room for 1000 floats in two tensors
  const Tensor a = Tensor::zeros({600}, Dtype::f32);
  EXPECT_EQ(limit.used_bytes(), 600 * sizeof(float) + kObject);
  try {
    (void)Tensor::zeros({500}, Dtype::f32);
    FAIL() << "600 + 500 floats passed a limit of 1000";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "a test model: building it needs more than 5.9 KiB of tensors (it had 3.3 KiB and asked "
                           "for 3.0 KiB more)");
  }
  EXPECT_EQ(limit.used_bytes(), 600 * sizeof(float) + kObject);  // the refused one is not counted
  (void)Tensor::zeros({400}, Dtype::f32);                         // exactly up to the limit is allowed
}

// A tensor of one value still costs its objects: a bound of 64 KiB holds 63 of them, not
// 16 000 (what a trillion one-unit layers would otherwise build before the bound noticed).
TEST(AllocationLimit, ChargesEachTensorItsObjectsToo) {
  AllocationLimit limit(64 * 1024, "tiny tensors");
  int made = 0;
  try {
    for (; made < 100000; ++made) (void)Tensor::zeros({1}, Dtype::f32);
  } catch (const Error&) {
  }
  EXPECT_EQ(made, 64 * 1024 / static_cast<int>(kObject + sizeof(float)));
}

TEST(AllocationLimit, AHugeRequestIsAnErrorNotAnAllocation) {
  AllocationLimit limit(std::size_t{64} << 20, "cleaner.h5: config declares a cleaner of 1 x LSTM(60000)");
  // 4 gates x 60000 x 60000 floats: 54 GiB, never asked of the system.
  try {
    (void)Tensor::empty({4 * 60000, 60000}, Dtype::f32);
    FAIL() << "54 GiB passed a limit of 64 MiB";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than 64.0 MiB of tensors (it had 0.0 KiB and asked for 53.6 GiB more)"),
              std::string::npos)
        << e.what();
  }
}

TEST(AllocationLimit, TheInnermostScopeCountsAndTheLimitEndsWithItsScope) {
  AllocationLimit outer(100 * sizeof(double) + kObject, "outer");
  {
    AllocationLimit inner(10 * sizeof(double) + kObject, "inner");
    EXPECT_THROW((void)Tensor::zeros({20}, Dtype::f64), Error);
    (void)Tensor::zeros({10}, Dtype::f64);
    EXPECT_EQ(inner.used_bytes(), 10 * sizeof(double) + kObject);
  }
  EXPECT_EQ(outer.used_bytes(), 0u);
  (void)Tensor::zeros({100}, Dtype::f64);
  EXPECT_EQ(outer.used_bytes(), 100 * sizeof(double) + kObject);
}

TEST(AllocationLimit, OtherThreadsAreNotLimited) {
  AllocationLimit limit(16, "this thread");
  bool allocated = false;
  std::thread([&] { allocated = Tensor::zeros({1 << 16}, Dtype::f32).numel() == (1 << 16); }).join();
  EXPECT_TRUE(allocated);
  EXPECT_EQ(limit.used_bytes(), 0u);
}

}  // namespace
}  // namespace mograd
