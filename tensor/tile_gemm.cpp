#include "tensor/tile_gemm.h"

#include <algorithm>

#include "tensor/parallel.h"
#include "tensor/simd.h"

namespace mograd {
namespace {

namespace ei = Eigen::internal;
using simd::Packet;

// The tile's loops have fixed trip counts and must be unrolled for its accumulators to live
// in registers; -O3 does that by itself, -O2 (RelWithDebInfo) only when asked.
#if defined(__GNUC__) && !defined(__clang__)
#define TILE_UNROLL _Pragma("GCC unroll 32")
#else
#define TILE_UNROLL
#endif

// Accumulators + B's packets + the broadcast must fit the register file (see tile_gemm.h).
constexpr bool kManyRegisters = simd::kVectorRegisters >= 32;
constexpr int kTileRows = kManyRegisters || simd::kFusedMultiplyAdd ? 6 : 4;
constexpr int kTilePackets = kManyRegisters ? 4 : 2;
constexpr int kSingleRowPackets = simd::kVectorRegisters / 2;
// The depth is cut into blocks of this many so that the slice of B a column strip reads
// (128 rows × 4 packets of AVX-512: 32 KB) stays in L1 while the tiles walk down the rows.
constexpr std::int64_t kDepthBlock = 128;
// tile_gemm_bt's tile: R rows × NC columns of dot products, plus NC packets of B and one of A.
constexpr int kDotRows = kManyRegisters ? 4 : 2;
constexpr int kDotCols = 4;
// tile_gemm_at: the depth chunk, and below this many multiply-adds per packet of columns
// the work stays on one thread.
constexpr std::int64_t kAtChunk = 128;
constexpr std::int64_t kPieceWork = 1 << 16;

// C[0, R) × [0, NP packets) op= A(0..R, 0..depth) · B.
template <class T, Into I, int R, int NP>
void tile(StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c, std::int64_t ldc) {
  using Pk = Packet<T>;
  constexpr int L = simd::kLanes<T>;
  Pk acc[R][NP];
  TILE_UNROLL for (int r = 0; r < R; ++r)
    TILE_UNROLL for (int q = 0; q < NP; ++q) acc[r][q] = I == Into::chain ? ei::ploadu<Pk>(c + r * ldc + q * L) : ei::pset1<Pk>(T(0));
  for (std::int64_t d = 0; d < depth; ++d) {
    Pk bq[NP];
    TILE_UNROLL for (int q = 0; q < NP; ++q) bq[q] = ei::ploadu<Pk>(b + d * ldb + q * L);
    const T* ad = a.data + d * a.depth;
    TILE_UNROLL for (int r = 0; r < R; ++r) {
      const Pk ar = ei::pset1<Pk>(ad[r * a.row]);
      TILE_UNROLL for (int q = 0; q < NP; ++q) acc[r][q] = ei::pmadd(ar, bq[q], acc[r][q]);
    }
  }
  TILE_UNROLL for (int r = 0; r < R; ++r)
    TILE_UNROLL for (int q = 0; q < NP; ++q) {
      T* cq = c + r * ldc + q * L;
      ei::pstoreu(cq, I == Into::add ? ei::padd(ei::ploadu<Pk>(cq), acc[r][q]) : acc[r][q]);
    }
}

// A tile of exactly m < kTileRows rows (the bottom of a strip).
template <class T, Into I, int NP, int R = kTileRows - 1>
void tail_rows(std::int64_t m, StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c, std::int64_t ldc) {
  if constexpr (R > 0) {
    if (m == R) tile<T, I, R, NP>(a, depth, b, ldb, c, ldc);
    else tail_rows<T, I, NP, R - 1>(m, a, depth, b, ldb, c, ldc);
  }
}

// One column strip, NP packets wide, all m rows.
template <class T, Into I, int NP>
void strip(std::int64_t m, StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c, std::int64_t ldc) {
  std::int64_t r = 0;
  for (; r + kTileRows <= m; r += kTileRows) tile<T, I, kTileRows, NP>(a.rows_from(r), depth, b, ldb, c + r * ldc, ldc);
  tail_rows<T, I, NP>(m - r, a.rows_from(r), depth, b, ldb, c + r * ldc, ldc);
}

// A strip of exactly np < kTilePackets packets (the right edge).
template <class T, Into I, int NP = kTilePackets - 1>
void tail_packets(std::int64_t np, std::int64_t m, StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c,
                  std::int64_t ldc) {
  if constexpr (NP > 0) {
    if (np == NP) strip<T, I, NP>(m, a, depth, b, ldb, c, ldc);
    else tail_packets<T, I, NP - 1>(np, m, a, depth, b, ldb, c, ldc);
  }
}

// The columns past the last whole packet, one scalar chain per value: the same operations,
// in the same order, as a packet lane.
template <class T, Into I>
void tail_columns(std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b, std::int64_t ldb, T* c,
                  std::int64_t ldc) {
  for (std::int64_t j = 0; j < n; ++j)
    for (std::int64_t r = 0; r < m; ++r) {
      T* cv = c + r * ldc + j;
      T acc = I == Into::chain ? *cv : T(0);
      for (std::int64_t d = 0; d < depth; ++d) acc = simd::madd(a.data[r * a.row + d * a.depth], b[d * ldb + j], acc);
      *cv = I == Into::add ? *cv + acc : acc;
    }
}

template <class T, Into I>
void gemm_block(std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b, std::int64_t ldb, T* c,
                std::int64_t ldc) {
  constexpr std::int64_t L = simd::kLanes<T>;
  std::int64_t j = 0;
  // One row (a streamed frame, batch 1) is a pass over B bound by memory: a wide tile reads
  // long contiguous runs of each B row.
  if (m == 1)
    for (; j + kSingleRowPackets * L <= n; j += kSingleRowPackets * L)
      tile<T, I, 1, kSingleRowPackets>(a, depth, b + j, ldb, c + j, ldc);
  for (; j + kTilePackets * L <= n; j += kTilePackets * L) strip<T, I, kTilePackets>(m, a, depth, b + j, ldb, c + j, ldc);
  tail_packets<T, I>((n - j) / L, m, a, depth, b + j, ldb, c + j, ldc);
  j += (n - j) / L * L;
  tail_columns<T, I>(m, n - j, depth, a, b + j, ldb, c + j, ldc);
}

template <class T, bool Acc, int R, int NC>
void dot_tile(T* c, std::int64_t ldc, const T* a, std::int64_t lda, const T* b, std::int64_t ldb, std::int64_t depth) {
  using Pk = Packet<T>;
  constexpr int L = simd::kLanes<T>;
  Pk acc[R][NC];
  for (int r = 0; r < R; ++r)
    for (int q = 0; q < NC; ++q) acc[r][q] = ei::pset1<Pk>(T(0));
  // Whole packets first, the zero-padded tail once after: with the tail's branch inside
  // the loop the compiler kept the accumulators on the stack.
  std::int64_t d = 0;
  for (; d + L <= depth; d += L) {
    Pk w[NC];
    for (int q = 0; q < NC; ++q) w[q] = ei::ploadu<Pk>(b + q * ldb + d);
    for (int r = 0; r < R; ++r) {
      const Pk x = ei::ploadu<Pk>(a + r * lda + d);
      for (int q = 0; q < NC; ++q) acc[r][q] = ei::pmadd(x, w[q], acc[r][q]);
    }
  }
  if (d < depth) {
    Pk w[NC];
    for (int q = 0; q < NC; ++q) w[q] = simd::load_first(b + q * ldb + d, depth - d);
    for (int r = 0; r < R; ++r) {
      const Pk x = simd::load_first(a + r * lda + d, depth - d);
      for (int q = 0; q < NC; ++q) acc[r][q] = ei::pmadd(x, w[q], acc[r][q]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int q = 0; q < NC; ++q) {
      const T v = ei::predux(acc[r][q]);
      c[r * ldc + q] = Acc ? c[r * ldc + q] + v : v;
    }
}

template <class T, bool Acc, int R>
void dot_rows(T* c, std::int64_t ldc, const T* a, std::int64_t lda, const T* b, std::int64_t ldb, std::int64_t depth,
              std::int64_t n) {
  std::int64_t q = 0;
  for (; q + kDotCols <= n; q += kDotCols) dot_tile<T, Acc, R, kDotCols>(c + q, ldc, a, lda, b + q * ldb, ldb, depth);
  for (; q < n; ++q) dot_tile<T, Acc, R, 1>(c + q, ldc, a, lda, b + q * ldb, ldb, depth);
}

template <class T, bool Acc>
void dot_gemm(std::int64_t m, std::int64_t n, std::int64_t depth, const T* a, std::int64_t lda, const T* b,
              std::int64_t ldb, T* c, std::int64_t ldc) {
  std::int64_t r = 0;
  for (; r + kDotRows <= m; r += kDotRows) dot_rows<T, Acc, kDotRows>(c + r * ldc, ldc, a + r * lda, lda, b, ldb, depth, n);
  for (; r < m; ++r) dot_rows<T, Acc, 1>(c + r * ldc, ldc, a + r * lda, lda, b, ldb, depth, n);
}

}  // namespace

template <class T>
void tile_gemm(Into into, std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b,
               std::int64_t ldb, T* c, std::int64_t ldc) {
  if (m <= 0 || n <= 0) return;
  if (into == Into::add) return gemm_block<T, Into::add>(m, n, depth, a, b, ldb, c, ldc);  // one sum per value
  if (depth == 0 && into == Into::overwrite) return gemm_block<T, Into::overwrite>(m, n, 0, a, b, ldb, c, ldc);
  // Depth blocks: the first overwrites (or chains), the others resume the chain from C.
  for (std::int64_t d0 = 0; d0 < depth; d0 += kDepthBlock) {
    const std::int64_t dn = std::min(kDepthBlock, depth - d0);
    const StridedA<T> ad = a.depth_from(d0);
    if (d0 == 0 && into == Into::overwrite) gemm_block<T, Into::overwrite>(m, n, dn, ad, b, ldb, c, ldc);
    else gemm_block<T, Into::chain>(m, n, dn, ad, b + d0 * ldb, ldb, c, ldc);
  }
}

template <class T>
void tile_gemm_bt(bool accumulate, std::int64_t m, std::int64_t n, std::int64_t depth, const T* a, std::int64_t lda,
                  const T* b, std::int64_t ldb, T* c, std::int64_t ldc) {
  if (accumulate) dot_gemm<T, true>(m, n, depth, a, lda, b, ldb, c, ldc);
  else dot_gemm<T, false>(m, n, depth, a, lda, b, ldb, c, ldc);
}

template <class T>
void tile_gemm_at(std::int64_t m, std::int64_t n, std::int64_t depth, const T* a, std::int64_t lda, const T* b,
                  std::int64_t ldb, T* c, std::int64_t ldc) {
  constexpr std::int64_t L = simd::kLanes<T>;
  const std::int64_t packets = (n + L - 1) / L;
  parallel_for(packets, std::max<std::int64_t>(1, kPieceWork / std::max<std::int64_t>(m * depth * L, 1)),
               [&](std::int64_t p0, std::int64_t p1) {
                 const std::int64_t c0 = p0 * L, c1 = std::min(n, p1 * L);
                 for (std::int64_t k0 = 0; k0 < depth; k0 += kAtChunk) {
                   const std::int64_t kn = std::min(kAtChunk, depth - k0);
                   const StridedA<T> at{a + k0 * lda, 1, lda};  // Aᵀ(r, d) = A[d, r]
                   if (k0 == 0) gemm_block<T, Into::overwrite>(m, c1 - c0, kn, at, b + c0, ldb, c + c0, ldc);
                   else gemm_block<T, Into::add>(m, c1 - c0, kn, at, b + k0 * ldb + c0, ldb, c + c0, ldc);
                 }
               });
}

template <class T> TileShape tile_shape() { return {kTileRows, kTilePackets, kSingleRowPackets, simd::kLanes<T>}; }

#define MOGRAD_TILE_GEMM(T)                                                                                           \
  template void tile_gemm<T>(Into, std::int64_t, std::int64_t, std::int64_t, StridedA<T>, const T*, std::int64_t, T*, \
                             std::int64_t);                                                                           \
  template void tile_gemm_bt<T>(bool, std::int64_t, std::int64_t, std::int64_t, const T*, std::int64_t, const T*,     \
                                std::int64_t, T*, std::int64_t);                                                      \
  template void tile_gemm_at<T>(std::int64_t, std::int64_t, std::int64_t, const T*, std::int64_t, const T*,          \
                                std::int64_t, T*, std::int64_t);                                                      \
  template TileShape tile_shape<T>();
MOGRAD_TILE_GEMM(float)
MOGRAD_TILE_GEMM(double)
#undef MOGRAD_TILE_GEMM

}  // namespace mograd
