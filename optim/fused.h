#pragma once
// Internal to optim/: the loop the fused optimizer updates run in, and an exactly rounded
// vectorised sqrt for them.
//
// Determinism. An update is elementwise, but how an element is computed can still depend
// on where the work is cut: Eigen runs the aligned middle of a range in SIMD packets and
// its ends in scalar code, and the two need not agree to the last bit (contraction into
// FMAs, and see ExactSqrt). parallel_for cuts [0, n) at points that depend on the thread
// count, so the kernels here cut the tensor into fixed blocks of kBlock elements instead
// and hand whole blocks to the threads: each element then sees the same instructions at
// any thread count. A block's buffers (parameter, gradient, two moments) also stay in cache
// while the few statements of an update run over it, so the update is one pass over
// memory without temporaries.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "tensor/eigen_map.h"
#include "tensor/parallel.h"

namespace mograd::optim_detail {

inline constexpr std::int64_t kBlock = 1024;  // a multiple of 16, so blocks keep the buffer's 64-byte alignment

// body(offset, length) over consecutive blocks of [0, n), in parallel above kParallelGrain.
template <class Body> void for_each_block(std::int64_t n, Body&& body) {
  const std::int64_t blocks = (n + kBlock - 1) / kBlock;
  parallel_for(blocks, std::max<std::int64_t>(1, kParallelGrain / kBlock), [&](std::int64_t b0, std::int64_t b1) {
    for (std::int64_t b = b0; b < b1; ++b) {
      const std::int64_t s = b * kBlock;
      body(s, std::min(kBlock, n - s));
    }
  });
}

// sqrt, correctly rounded in both Eigen's packet path and its scalar path. With
// EIGEN_FAST_MATH (Eigen's default) ArrayBase::sqrt() packets compute float sqrt — and,
// under AVX-512, double sqrt too — from an rsqrt estimate and one Newton step: off by an
// ulp for many inputs, and different from the scalar std::sqrt applied to the unaligned
// ends of a range. The hardware sqrt instructions are exact.
struct ExactSqrt {
  template <class T> T operator()(const T& x) const { return std::sqrt(x); }
#if defined(EIGEN_VECTORIZE_AVX512)
  __m512 packetOp(const __m512& x) const { return _mm512_sqrt_ps(x); }
  __m512d packetOp(const __m512d& x) const { return _mm512_sqrt_pd(x); }
#endif
#if defined(EIGEN_VECTORIZE_AVX)
  __m256 packetOp(const __m256& x) const { return _mm256_sqrt_ps(x); }
  __m256d packetOp(const __m256d& x) const { return _mm256_sqrt_pd(x); }
#endif
#if defined(EIGEN_VECTORIZE_SSE2)
  __m128 packetOp(const __m128& x) const { return _mm_sqrt_ps(x); }
  __m128d packetOp(const __m128d& x) const { return _mm_sqrt_pd(x); }
#endif
};

}  // namespace mograd::optim_detail

namespace Eigen::internal {
template <> struct functor_traits<mograd::optim_detail::ExactSqrt> {
  enum {
    Cost = 5 * NumTraits<float>::MulCost,
    // Vectorised only where the packetOp overloads above exist (x86); scalar elsewhere.
#if defined(EIGEN_VECTORIZE_SSE2) || defined(EIGEN_VECTORIZE_AVX) || defined(EIGEN_VECTORIZE_AVX512)
    PacketAccess = 1
#else
    PacketAccess = 0
#endif
  };
};
}  // namespace Eigen::internal
