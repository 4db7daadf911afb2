#include "tensor/ops_linalg.h"

#include <algorithm>

#include "tensor/eigen_map.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

struct GemmDims {
  std::int64_t m, k, n;
};

GemmDims check_dims(const Shape& a, const Shape& b, bool ta, bool tb, const char* op) {
  int r = a.rank();
  std::int64_t am = ta ? a[r - 1] : a[r - 2], ak = ta ? a[r - 2] : a[r - 1];
  std::int64_t bk = tb ? b[r - 1] : b[r - 2], bn = tb ? b[r - 2] : b[r - 1];
  if (ak != bk)
    fail("[{}] inner dimensions differ: {}{} and {}{}", op, a.str(), ta ? "ᵀ" : "", b.str(), tb ? "ᵀ" : "");
  return {am, ak, bn};
}

// ---- Work decomposition -------------------------------------------------------------------
//
// Eigen threads a GEMM of at least 2 × 50000 multiply-adds (its kMinTaskSize) itself, and
// then blocks the inner dimension k for that thread count (its kc), so a long inner
// dimension — a weight gradient xᵀ·g summed over B·T rows — is summed in other pieces at 2
// threads than at 1: other bits ([256, 6400]ᵀ · [6400, 34] differed in 94 % of its
// elements). So a product that large is cut here instead, into 2 to 8 blocks of output rows
// (or columns, when it has fewer rows) whose boundaries come from the shapes alone, each a
// whole single-threaded Eigen GEMM (inside our parallel_for's team, or with one thread,
// Eigen does not thread); each output element is summed the same way at any thread count.
// Smaller products are one GEMM, which Eigen does not thread.
constexpr std::int64_t kGemmSplitWork = 100000;  // Eigen threads at 2 × 50000
constexpr std::int64_t kGemmBlockWork = 50000;   // a block per this much work, from 2...
constexpr std::int64_t kGemmMaxBlocks = 8;       // ...to 8 blocks (1, 2, 4 or 8 threads balanced)

// c += a · b, where a and b are (transposed) maps and c a map.
template <class CMap, class AExpr, class BExpr>
void product_add(CMap& c, const AExpr& a, const BExpr& b) {
  const std::int64_t m = c.rows(), n = c.cols(), work = m * n * a.cols();
  if (work < kGemmSplitWork || std::max(m, n) < 2) {
    c.noalias() += a * b;
    return;
  }
  const bool by_rows = m >= n;
  const std::int64_t dim = by_rows ? m : n;
  const std::int64_t blocks = std::clamp<std::int64_t>(work / kGemmBlockWork, 2, std::min(kGemmMaxBlocks, dim));
  const std::int64_t align = dim >= 16 * blocks ? 16 : 1;  // whole register tiles where there are enough rows
  auto bound = [&](std::int64_t i) { return i == blocks ? dim : dim * i / blocks / align * align; };
  parallel_for(blocks, 2, [&](std::int64_t s, std::int64_t e) {
    for (std::int64_t i = s; i < e; ++i) {
      const std::int64_t b0 = bound(i), len = bound(i + 1) - b0;
      if (len <= 0) continue;
      if (by_rows) c.middleRows(b0, len).noalias() += a.middleRows(b0, len) * b;
      else c.middleCols(b0, len).noalias() += a * b.middleCols(b0, len);
    }
  });
}

// c = beta * c + op(a) · op(b) on raw row-major buffers.
template <class T>
void gemm(const T* a, const T* b, T* c, GemmDims d, bool ta, bool tb, T beta) {
  ConstMatrixMap<T> A(a, ta ? d.k : d.m, ta ? d.m : d.k);
  ConstMatrixMap<T> B(b, tb ? d.n : d.k, tb ? d.k : d.n);
  MatrixMap<T> C(c, d.m, d.n);
  if (beta == T(0)) C.setZero();
  else if (beta != T(1)) C *= beta;
  if (d.k == 0) return;
  if (!ta && !tb) product_add(C, A, B);
  else if (ta && !tb) product_add(C, A.transpose(), B);
  else if (!ta && tb) product_add(C, A, B.transpose());
  else product_add(C, A.transpose(), B.transpose());
}

}  // namespace

Tensor matmul(const Tensor& a, const Tensor& b, bool ta, bool tb) {
  if (a.rank() != 2 || b.rank() != 2) fail("[matmul] expected two matrices, got {} and {}", a.shape().str(), b.shape().str());
  check_same_dtype(a, b, "matmul");
  GemmDims d = check_dims(a.shape(), b.shape(), ta, tb, "matmul");
  Tensor out = Tensor::empty(Shape{d.m, d.n}, a.dtype());
  matmul_into(out, a, b, ta, tb, 0.0);
  return out;
}

void matmul_into(Tensor& out, const Tensor& a, const Tensor& b, bool ta, bool tb, double beta) {
  // check_dims indexes dims rank-1 and rank-2: anything but matrices would read out of bounds.
  if (a.rank() != 2 || b.rank() != 2) fail("[matmul] expected two matrices, got {} and {}", a.shape().str(), b.shape().str());
  check_same_dtype(a, b, "matmul");
  check_same_dtype(out, a, "matmul");
  GemmDims d = check_dims(a.shape(), b.shape(), ta, tb, "matmul");
  if (out.rank() != 2 || out.shape()[0] != d.m || out.shape()[1] != d.n)
    fail("[matmul] output has shape {}, the product is [{}, {}]", out.shape().str(), d.m, d.n);
  dispatch(a.dtype(), [&](auto tag) {
    using T = decltype(tag);
    gemm<T>(a.data<T>(), b.data<T>(), out.data<T>(), d, ta, tb, T(beta));
  });
}

Tensor bmm(const Tensor& a, const Tensor& b, bool ta, bool tb) {
  if (a.rank() != 3 || b.rank() != 3 || a.shape()[0] != b.shape()[0])
    fail("[bmm] expected two batches of matrices [B, M, K] and [B, K, N], got {} and {}", a.shape().str(), b.shape().str());
  check_same_dtype(a, b, "bmm");
  GemmDims d = check_dims(a.shape(), b.shape(), ta, tb, "bmm");
  std::int64_t batch = a.shape()[0];
  Tensor out = Tensor::empty(Shape{batch, d.m, d.n}, a.dtype());
  dispatch(a.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T *pa = a.data<T>(), *pb = b.data<T>();
    T* po = out.data<T>();
    std::int64_t sa = d.m * d.k, sb = d.k * d.n, so = d.m * d.n;
    // Many small products: one per thread; few large ones: one at a time, each cut into
    // blocks over the threads (gemm). The bits are the same either way.
    bool per_thread = batch >= num_threads() && d.m * d.n * d.k < (1 << 21);
    if (per_thread) {
      parallel_for(batch, 2, [&](std::int64_t s, std::int64_t e) {
        for (std::int64_t i = s; i < e; ++i) gemm<T>(pa + i * sa, pb + i * sb, po + i * so, d, ta, tb, T(0));
      });
    } else {
      for (std::int64_t i = 0; i < batch; ++i) gemm<T>(pa + i * sa, pb + i * sb, po + i * so, d, ta, tb, T(0));
    }
  });
  return out;
}

}  // namespace mograd
