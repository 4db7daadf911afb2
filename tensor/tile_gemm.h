#pragma once
// Register-tiled matrix products on buffers read in place: the kernels of the LSTM
// (layers/lstm_kernels.cpp: the input projection, h·W_hh per step, da·W_hhᵀ, the weight
// gradients) and of conv1d (tensor/conv1d.cpp: a window matrix times the weights).
//
// Why not Eigen's GEMM: it copies ("packs") both operands before multiplying. Per LSTM step
// the weights are the same matrix every time and there are only B ≈ 32 rows, so repacking
// costs as much as the product; a convolution's window matrix is `kernel` times the input
// it views. And Eigen's results change with its blocking, which changes with the thread
// count. These kernels read A one value at a time as a broadcast and B and C as rows of
// SIMD packets, with no packing and no zero-fill, and every C value is computed the same
// way whichever tile, lane or tail computes it: the bits do not depend on how the rows,
// columns or depth are cut, so callers may split the work over threads freely.
//
// The register tile is chosen per instruction set (tile_shape): with AVX-512's 32 vector
// registers 6 rows × 4 packets (24 accumulators), with AVX2's 16 registers 6 × 2 (12, the
// shape of BLIS's Haswell kernel), without FMA 4 × 2. Tested against float64 on every
// path a build has (tests/tensor/test_tile_gemm.cpp); `mograd bench gemm` measures them.
#include <cstdint>

namespace mograd {

// A(r, d) = data[r·row + d·depth]: a row-major matrix (depth = 1), a transposed one
// (row = 1), or the window matrix of a convolution, whose rows overlap.
template <class T> struct StridedA {
  const T* data;
  std::int64_t row, depth;
  StridedA rows_from(std::int64_t r) const { return {data + r * row, row, depth}; }
  StridedA depth_from(std::int64_t d) const { return {data + d * depth, row, depth}; }
};

// How a product meets what C holds:
//   overwrite  C = A·B
//   chain      C = C + A·B as one chain of multiply-adds that starts from C's value, so a
//              product over depth [0, k) followed by one over [k, depth) gives the same bits
//              as one over [0, depth)
//   add        C = C + (A·B): the product summed from zero, then added to C
enum class Into { overwrite, chain, add };

// C [m, n] (ldc apart) op= A [m, depth] · B [depth, n] (ldb apart), as `into` says.
template <class T>
void tile_gemm(Into into, std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b,
               std::int64_t ldb, T* c, std::int64_t ldc);

// C [m, n] = (or += with `accumulate`) A [m, depth] · Bᵀ, B row-major [n, depth] read in
// place: each C value a SIMD dot product over d (zero-padded to whole packets) reduced
// across lanes in a fixed order. For few rows (the LSTM's one-step cell), where a
// transposed copy of B would cost more than the product.
template <class T>
void tile_gemm_bt(bool accumulate, std::int64_t m, std::int64_t n, std::int64_t depth, const T* a, std::int64_t lda,
                  const T* b, std::int64_t ldb, T* c, std::int64_t ldc);

// C [m, n] = Aᵀ·B for A [depth, m] and B [depth, n], row-major, with a long depth (a weight
// gradient summed over B·T rows). The depth is cut into fixed chunks so that a chunk of B
// stays in L1 while the row tiles read it; each chunk's sum is added to C in order (the
// bits depend on the chunk size, a constant). The columns are split over the threads.
template <class T>
void tile_gemm_at(std::int64_t m, std::int64_t n, std::int64_t depth, const T* a, std::int64_t lda, const T* b,
                  std::int64_t ldb, T* c, std::int64_t ldc);

// The register tile of this build: rows × packets (of `lanes` values) accumulated at once,
// and the packets of the single-row tile (a product with one row streams B once).
struct TileShape {
  int rows, packets, single_row_packets, lanes;
};
template <class T> TileShape tile_shape();

}  // namespace mograd
