#include "tensor/storage_pool.h"

#include <gtest/gtest.h>

#include <cstdint>

#include "test_util.h"

namespace mograd {
namespace {

bool aligned64(const void* p) { return reinterpret_cast<std::uintptr_t>(p) % 64 == 0; }

TEST(StoragePool, SizeClassRounding) {
  std::size_t prev = 0;
  auto check = [&](std::size_t bytes) {
    std::size_t c = storage_pool::size_class(bytes);
    ASSERT_GE(c, bytes) << bytes;
    ASSERT_GT(c, 0u) << bytes;
    ASSERT_EQ(c % 64, 0u) << bytes;
    if (bytes > 1024) {
      ASSERT_LE((c - bytes) * 8, bytes) << bytes << " -> " << c;  // at most 12.5 % waste
    } else if (bytes > 0) {
      ASSERT_LT(c - bytes, 64u) << bytes;
    }
    ASSERT_EQ(storage_pool::size_class(c), c) << "a class is its own class: " << c;
    ASSERT_GE(c, prev) << "monotonic at " << bytes;
  };
  for (std::size_t b = 0; b <= (1u << 17); ++b) {
    check(b);
    prev = storage_pool::size_class(b);
  }
  for (std::size_t b : {std::size_t{1} << 20, (std::size_t{1} << 20) + 1, (std::size_t{1} << 30) - 1,
                        (std::size_t{3} << 29) + 7, std::size_t{1} << 34}) {
    prev = 0;
    check(b);
  }
  EXPECT_EQ(storage_pool::size_class(1), 64u);
  EXPECT_EQ(storage_pool::size_class(1024), 1024u);
  EXPECT_EQ(storage_pool::size_class(1025), 1152u);
}

TEST(StoragePool, AFreedBlockIsReused) {
  const Shape shape{12345};  // a size no other test allocates
  void* first = nullptr;
  {
    Tensor t = Tensor::empty(shape);
    first = t.raw();
  }
  PoolStats before = storage_pool::stats();
  Tensor again = Tensor::empty(shape);
  PoolStats after = storage_pool::stats();
  EXPECT_EQ(after.hits, before.hits + 1);
  EXPECT_EQ(after.misses, before.misses);
  EXPECT_EQ(again.raw(), first);  // the same block, handed back
  const std::size_t cls = storage_pool::size_class(12345 * sizeof(float));
  EXPECT_EQ(after.cached_bytes, before.cached_bytes - cls);
  EXPECT_EQ(after.live_bytes, before.live_bytes + cls);
}

TEST(StoragePool, SameClassDifferentSizeIsReused) {
  // 4000 and 4040 bytes both round to 4096.
  ASSERT_EQ(storage_pool::size_class(4000), storage_pool::size_class(4040));
  { Tensor t = Tensor::empty(Shape{1000}); }
  PoolStats before = storage_pool::stats();
  Tensor u = Tensor::empty(Shape{1010});
  EXPECT_EQ(storage_pool::stats().hits, before.hits + 1);
}

TEST(StoragePool, LiveAndCachedBytesTrackTensors) {
  const std::size_t cls = storage_pool::size_class(777 * sizeof(double));
  PoolStats s0 = storage_pool::stats();
  std::size_t live_after_alloc = 0;
  {
    Tensor t = Tensor::zeros(Shape{777}, Dtype::f64);
    Tensor view = t.reshape({7, 111});  // views do not allocate
    live_after_alloc = storage_pool::stats().live_bytes;
    EXPECT_EQ(live_after_alloc, s0.live_bytes + cls);
  }
  PoolStats s1 = storage_pool::stats();
  EXPECT_EQ(s1.live_bytes, live_after_alloc - cls);
  EXPECT_GE(s1.cached_bytes, cls);
}

TEST(StoragePool, EmptyCacheReturnsEverything) {
  { Tensor t = Tensor::empty(Shape{54321}); }
  EXPECT_GT(storage_pool::stats().cached_bytes, 0u);
  storage_pool::empty_cache();
  EXPECT_EQ(storage_pool::stats().cached_bytes, 0u);
  PoolStats before = storage_pool::stats();
  Tensor t = Tensor::empty(Shape{54321});
  EXPECT_EQ(storage_pool::stats().misses, before.misses + 1);
  EXPECT_EQ(storage_pool::stats().hits, before.hits);
}

TEST(StoragePool, DataIs64ByteAligned) {
  for (std::int64_t n : {1, 3, 16, 17, 255, 1000, 100'000})
    for (Dtype dt : {Dtype::f32, Dtype::f64}) {
      Tensor t = Tensor::empty(Shape{n}, dt);
      EXPECT_TRUE(aligned64(t.raw())) << n;
    }
  EXPECT_TRUE(aligned64(Tensor::scalar(1.0).raw()));
  EXPECT_TRUE(aligned64(Tensor::zeros(Shape{0}).raw()));
  void* p = storage_pool::allocate(100);
  EXPECT_TRUE(aligned64(p));
  storage_pool::release(p, 100);
}

}  // namespace
}  // namespace mograd
