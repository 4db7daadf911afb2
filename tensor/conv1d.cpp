#include "tensor/conv1d.h"

#include <algorithm>
#include <cstring>

#include "tensor/eigen_map.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

struct ConvDims {
  std::int64_t batch, length, out_length, cin, cout, kernel;
};

void check_geometry(const Conv1dGeometry& g) {
  if (g.stride < 1 || g.dilation < 1 || g.padding < 0)
    fail("[conv1d] stride {} and dilation {} must be >= 1 and padding {} >= 0", g.stride, g.dilation, g.padding);
}

ConvDims dims_of(const Shape& x, const Shape& w, const Conv1dGeometry& g) {
  check_geometry(g);
  if (x.rank() != 3) fail("[conv1d] input must be [B, T, Cin], got {}", x.str());
  if (w.rank() != 3) fail("[conv1d] weight must be [K, Cin, Cout], got {}", w.str());
  if (x[2] != w[1]) fail("[conv1d] input {} has {} channels, weight {} expects {}", x.str(), x[2], w.str(), w[1]);
  std::int64_t out = conv1d_output_length(x[1], w[0], g);
  if (out < 1)
    fail("[conv1d] input {} is too short for kernel {} with padding {} and dilation {}", x.str(), w[0], g.padding, g.dilation);
  return {x[0], x[1], out, x[2], w[2], w[0]};
}

// ---- Work decomposition -------------------------------------------------------------------
//
// Every GEMM below covers a block of output frames of one sequence, and blocks are cut from
// the shapes alone. So each output value is computed by the same GEMMs, in the same order,
// at any thread count: results are bit-identical at 1 and 2 threads.

// At most this many output frames per GEMM: long sequences (or a batch of one) still give
// the team several blocks, and the GEMM's inner dimension over frames (weight grad) stays
// below Eigen's inner blocking size, so Eigen never splits it.
constexpr std::int64_t kFrameBlock = 256;
// Eigen threads a GEMM only above 2 × 50000 multiply-adds (its kMinTaskSize). Below that
// much work in total we stay serial, and every GEMM is then single-threaded. Above it we
// always run inside our own team, even for a single block, because inside a parallel
// region Eigen's GEMMs are single-threaded: a threaded Eigen GEMM blocks its inner
// dimension differently (at most 320) and would round differently from one thread.
constexpr std::int64_t kMinParallelWork = 100000;
// Frames whose window hangs over an end of the sequence are copied (im2col) this many at a
// time into a small scratch buffer; there are about padding / stride of them at each end.
constexpr std::int64_t kBoundaryRows = 32;
// The weight gradient sums over every block of the batch: in this many fixed chunks (one
// partial sum each, added in chunk order), so the summation order does not depend on the
// thread count. 8 keeps 1, 2, 4 or 8 threads balanced.
constexpr std::int64_t kWeightGradChunks = 8;

// Output frames [begin, end) of sequence `seq`.
struct Block {
  std::int64_t seq, begin, end;
};

// `batch` sequences of `frames` output frames, each cut into equal blocks of at most
// kFrameBlock frames.
struct Blocks {
  std::int64_t frames, per_seq, count;
  Blocks(std::int64_t batch, std::int64_t frames)
      : frames(frames), per_seq((frames + kFrameBlock - 1) / kFrameBlock), count(batch * per_seq) {}
  Block operator[](std::int64_t i) const {
    std::int64_t j = i % per_seq;
    return {i / per_seq, frames * j / per_seq, frames * (j + 1) / per_seq};
  }
};

// body(begin, end) over tasks [0, n), whose total is `work` multiply-adds (see kMinParallelWork).
template <class Body> void run_tasks(std::int64_t n, std::int64_t work, Body body) {
  parallel_for(n, work < kMinParallelWork ? n + 1 : 1, body);
}

// ---- An unpacked GEMM kernel --------------------------------------------------------------
//
// Eigen's GEMM copies ("packs") both operands into panels before multiplying. For a
// convolution one operand is the window matrix, K times the size of the input it views,
// so packing it costs a fifth of the whole step. This kernel reads A in place instead, one
// value at a time as a broadcast, and B and C as rows of packets: C += A · B with
//   A(r, d) = a[r·row + d·depth]  (any strides: a window matrix, or its transpose),
//   B[d, :], C[r, :]              contiguous rows, ldb and ldc apart.
// Each C value is one chain of multiply-adds over d in order, starting from C's value: so
// the result does not depend on how the rows, columns or d are cut.

template <class T> using Packet = typename Eigen::internal::packet_traits<T>::type;

template <class T> struct StridedA {
  const T* data;
  std::int64_t row, depth;
  StridedA rows_from(std::int64_t r) const { return {data + r * row, row, depth}; }
};

// A register tile: C[0, R) × [0, NP packets) += A(0..R, 0..depth) · B. Pk may be a plain
// scalar (a one-element packet) for the last columns.
template <class Pk, int R, int NP, class T>
void gemm_tile(StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c, std::int64_t ldc) {
  using namespace Eigen::internal;
  constexpr int P = unpacket_traits<Pk>::size;
  Pk acc[R][NP];
  for (int r = 0; r < R; ++r)
    for (int q = 0; q < NP; ++q) acc[r][q] = ploadu<Pk>(c + r * ldc + q * P);
  for (std::int64_t d = 0; d < depth; ++d) {
    Pk bq[NP];
    for (int q = 0; q < NP; ++q) bq[q] = ploadu<Pk>(b + d * ldb + q * P);
    const T* ad = a.data + d * a.depth;
    for (int r = 0; r < R; ++r) {
      Pk ar = pset1<Pk>(ad[r * a.row]);
      for (int q = 0; q < NP; ++q) acc[r][q] = pmadd(ar, bq[q], acc[r][q]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int q = 0; q < NP; ++q) pstoreu(c + r * ldc + q * P, acc[r][q]);
}

// Register tiles: kTileRows rows × kTilePackets packets, the accumulators using 24 of 32
// vector registers (AVX-512), or 12 of 16 (AVX2). Two packets wide, B's panel (depth × 2
// packets) stays in L1 while the tile walks down the rows.
constexpr int kTilePackets = 2;
constexpr int kTileRows = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS >= 32 ? 12 : 6;

// The last m < R rows of a column strip, as one tile of exactly m rows.
template <class Pk, int NP, int R, class T>
void gemm_tail_rows(std::int64_t m, StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c,
                    std::int64_t ldc) {
  if constexpr (R > 0) {
    if (m == R) gemm_tile<Pk, R, NP>(a, depth, b, ldb, c, ldc);
    else gemm_tail_rows<Pk, NP, R - 1>(m, a, depth, b, ldb, c, ldc);
  }
}

// One column strip (NP packets wide) of C, all m rows.
template <class Pk, int NP, class T>
void gemm_strip(std::int64_t m, StridedA<T> a, std::int64_t depth, const T* b, std::int64_t ldb, T* c, std::int64_t ldc) {
  std::int64_t r = 0;
  for (; r + kTileRows <= m; r += kTileRows) gemm_tile<Pk, kTileRows, NP>(a.rows_from(r), depth, b, ldb, c + r * ldc, ldc);
  gemm_tail_rows<Pk, NP, kTileRows - 1>(m - r, a.rows_from(r), depth, b, ldb, c + r * ldc, ldc);
}

// C [m × n] += A [m × depth] · B [depth × n].
template <class T>
void gemm_unpacked(std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b, std::int64_t ldb, T* c,
                   std::int64_t ldc) {
  constexpr std::int64_t P = Eigen::internal::unpacket_traits<Packet<T>>::size;
  std::int64_t o = 0;
  for (; o + kTilePackets * P <= n; o += kTilePackets * P) gemm_strip<Packet<T>, kTilePackets>(m, a, depth, b + o, ldb, c + o, ldc);
  for (; o + P <= n; o += P) gemm_strip<Packet<T>, 1>(m, a, depth, b + o, ldb, c + o, ldc);
  for (; o < n; ++o) gemm_strip<T, 1>(m, a, depth, b + o, ldb, c + o, ldc);
}

// ---- Windows ------------------------------------------------------------------------------

// How the output frames of a convolution see one channels-last sequence x [length, channels]:
// the window of output frame t has `kernel` taps `dilation` frames apart, the first at frame
// t·stride − offset, and frames outside [0, length) read as zeros. With offset = padding
// this is the zero-padded input without a padded copy (a negative offset crops).
struct Window {
  std::int64_t length, channels, kernel, stride, dilation, offset;

  std::int64_t first(std::int64_t t) const { return t * stride - offset; }
  std::int64_t width() const { return kernel * channels; }

  // The output frames within [t0, t1) whose taps all lie inside the sequence: [lo, hi).
  std::pair<std::int64_t, std::int64_t> inside(std::int64_t t0, std::int64_t t1) const {
    std::int64_t lo = offset > 0 ? (offset + stride - 1) / stride : 0;
    std::int64_t last = length - 1 - (kernel - 1) * dilation + offset;  // largest first(t) that fits
    std::int64_t hi = last < 0 ? 0 : last / stride + 1;
    lo = std::clamp(lo, t0, t1);
    return {lo, std::clamp(hi, lo, t1)};
  }

  // im2col of output frames [t0, t1): one row of width() values per frame.
  template <class T> void copy(const T* x, std::int64_t t0, std::int64_t t1, T* cols) const {
    for (std::int64_t t = t0; t < t1; ++t)
      for (std::int64_t k = 0; k < kernel; ++k) {
        std::int64_t f = first(t) + k * dilation;
        T* dst = cols + (t - t0) * width() + k * channels;
        if (f >= 0 && f < length) std::memcpy(dst, x + f * channels, sizeof(T) * channels);
        else std::fill_n(dst, channels, T(0));
      }
  }
};

// Rows [t, t + rows) and columns [col, col + cols) of the window matrix of one sequence
// (row t: the window of output frame t), row_step apart in memory.
template <class T> struct Piece {
  const T* data;
  std::int64_t rows, cols, row_step, t, col;
};

// Hands the window matrix of output frames [t0, t1) of one sequence to product(piece) in
// pieces. Frames whose window lies inside the sequence are read in place (row t of the
// window matrix starts stride·channels after row t − 1; with dilation 1 a window is one
// contiguous run, otherwise each tap is its own piece). The few frames at the ends are
// copied with their zeros into `scratch` (kBoundaryRows × width) first.
template <class T, class Product>
void for_window_pieces(const T* x, const Window& v, std::int64_t t0, std::int64_t t1, T* scratch, Product product) {
  auto [lo, hi] = v.inside(t0, t1);
  if (lo < hi) {
    const T* start = x + v.first(lo) * v.channels;
    const std::int64_t step = v.stride * v.channels;
    if (v.dilation == 1) {
      product(Piece<T>{start, hi - lo, v.width(), step, lo, 0});
    } else {
      for (std::int64_t k = 0; k < v.kernel; ++k)
        product(Piece<T>{start + k * v.dilation * v.channels, hi - lo, v.channels, step, lo, k * v.channels});
    }
  }
  auto copied = [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t t = begin; t < end; t += kBoundaryRows) {
      std::int64_t n = std::min(kBoundaryRows, end - t);
      v.copy(x, t, t + n, scratch);
      product(Piece<T>{scratch, n, v.width(), v.width(), t, 0});
    }
  };
  copied(t0, lo);
  copied(hi, t1);
}

// y[s, t, :] = bias + Σ_k x_s[window tap k of frame t] · w[k]  for `batch` sequences x_s read
// through `v`, with w [K·C, cout] and y [batch, out_length, cout]; bias may be null.
// Both the forward pass and (for stride 1) the input gradient are this.
template <class T>
void correlate(const T* x, std::int64_t batch, const Window& v, const T* w, std::int64_t cout, const T* bias, T* y,
               std::int64_t out_length) {
  Blocks blocks(batch, out_length);
  run_tasks(blocks.count, batch * out_length * v.width() * cout, [&](std::int64_t b, std::int64_t e) {
    Tensor scratch = Tensor::empty(Shape{kBoundaryRows, v.width()}, dtype_of<T>());
    for (std::int64_t i = b; i < e; ++i) {
      Block blk = blocks[i];
      T* ys = y + blk.seq * out_length * cout;
      // The GEMMs add to the bias (or zero).
      auto rows = MatrixMap<T>(ys, out_length, cout).middleRows(blk.begin, blk.end - blk.begin);
      if (bias) rows.rowwise() = Eigen::Map<const Eigen::Matrix<T, 1, Eigen::Dynamic>>(bias, cout);
      else rows.setZero();
      for_window_pieces(x + blk.seq * v.length * v.channels, v, blk.begin, blk.end, scratch.data<T>(),
                        [&](const Piece<T>& p) {
                          gemm_unpacked(p.rows, cout, p.cols, StridedA<T>{p.data, p.row_step, 1}, w + p.col * cout, cout,
                                        ys + p.t * cout, cout);
                        });
    }
  });
}

// w [K, Cin, Cout] flipped in time with each tap transposed: [K, Cout, Cin], tap k = w[K−1−k]ᵀ.
Tensor flipped_transposed(const Tensor& w) {
  const std::int64_t kernel = w.shape()[0], cin = w.shape()[1], cout = w.shape()[2];
  Tensor wf = Tensor::empty(Shape{kernel, cout, cin}, w.dtype());
  dispatch(w.dtype(), [&](auto tag) {
    using T = decltype(tag);
    for (std::int64_t k = 0; k < kernel; ++k)
      MatrixMap<T>(wf.data<T>() + k * cout * cin, cout, cin) =
          ConstMatrixMap<T>(w.data<T>() + (kernel - 1 - k) * cin * cout, cin, cout).transpose();
  });
  return wf;
}

// The input gradient for any geometry: each output frame's gradient, spread over its window
// (gy · Wᵀ), scatter-added into place. Sequences in parallel: their gradients do not overlap.
template <class T> void input_grad_scatter(const T* gy, const T* w, const ConvDims& d, const Window& v, T* gx) {
  ConstMatrixMap<T> W(w, v.width(), d.cout);
  run_tasks(d.batch, d.batch * d.out_length * v.width() * d.cout, [&](std::int64_t b, std::int64_t e) {
    const std::int64_t rows = std::min(kFrameBlock, d.out_length);
    Tensor cols = Tensor::empty(Shape{rows, v.width()}, dtype_of<T>());
    for (std::int64_t s = b; s < e; ++s) {
      T* gxs = gx + s * d.length * d.cin;
      std::fill_n(gxs, d.length * d.cin, T(0));
      for (std::int64_t t0 = 0; t0 < d.out_length; t0 += rows) {
        const std::int64_t n = std::min(rows, d.out_length - t0);
        MatrixMap<T> C(cols.data<T>(), n, v.width());
        C.noalias() = ConstMatrixMap<T>(gy + (s * d.out_length + t0) * d.cout, n, d.cout) * W.transpose();
        for (std::int64_t t = t0; t < t0 + n; ++t)
          for (std::int64_t k = 0; k < d.kernel; ++k) {
            std::int64_t f = v.first(t) + k * v.dilation;
            if (f >= 0 && f < d.length)
              Segment<T>(gxs + f * d.cin, d.cin) += ConstSegment<T>(C.data() + (t - t0) * v.width() + k * d.cin, d.cin);
          }
      }
    }
  });
}

}  // namespace

std::int64_t conv1d_output_length(std::int64_t length, std::int64_t kernel, const Conv1dGeometry& g) {
  std::int64_t span = g.dilation * (kernel - 1) + 1;
  std::int64_t room = length + 2 * g.padding - span;
  return room < 0 ? 0 : room / g.stride + 1;
}

Tensor conv1d_forward(const Tensor& x, const Tensor& w, const Tensor& bias, const Conv1dGeometry& g) {
  check_same_dtype(x, w, "conv1d");
  ConvDims d = dims_of(x.shape(), w.shape(), g);
  if (bias.defined() && !(bias.shape() == Shape{d.cout}))
    fail("[conv1d] bias must be [{}], got {}", d.cout, bias.shape().str());
  if (bias.defined()) check_same_dtype(x, bias, "conv1d");
  Tensor y = Tensor::empty(Shape{d.batch, d.out_length, d.cout}, x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const Window v{d.length, d.cin, d.kernel, g.stride, g.dilation, g.padding};
    correlate(x.data<T>(), d.batch, v, w.data<T>(), d.cout, bias.defined() ? bias.data<T>() : nullptr, y.data<T>(),
              d.out_length);
  });
  return y;
}

Tensor conv1d_input_grad(const Tensor& gy, const Tensor& w, std::int64_t length, const Conv1dGeometry& g) {
  check_same_dtype(gy, w, "conv1d_input_grad");
  if (gy.rank() != 3 || w.rank() != 3 || gy.shape()[2] != w.shape()[2])
    fail("[conv1d_input_grad] gradient {} does not match weight {}", gy.shape().str(), w.shape().str());
  ConvDims d = dims_of(Shape{gy.shape()[0], length, w.shape()[1]}, w.shape(), g);
  if (gy.shape()[1] != d.out_length)
    fail("[conv1d_input_grad] gradient {} has {} frames, the convolution gives {}", gy.shape().str(), gy.shape()[1], d.out_length);
  Tensor gx = Tensor::empty(Shape{d.batch, d.length, d.cin}, gy.dtype());
  if (g.stride == 1) {
    // With stride 1 the input gradient is itself a correlation, of gy with the kernel
    // flipped in time and transposed per tap:
    //   gx[s] = Σ_k gy[s + k·dilation − q] · w[K−1−k]ᵀ,   q = (K−1)·dilation − padding,
    // with gy zero outside its frames: the forward GEMM on gy, no scatter.
    Tensor wf = flipped_transposed(w);
    dispatch(gy.dtype(), [&](auto tag) {
      using T = decltype(tag);
      const Window v{d.out_length, d.cout, d.kernel, 1, g.dilation, (d.kernel - 1) * g.dilation - g.padding};
      correlate(gy.data<T>(), d.batch, v, wf.data<T>(), d.cin, static_cast<const T*>(nullptr), gx.data<T>(), d.length);
    });
    return gx;
  }
  dispatch(gy.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const Window v{d.length, d.cin, d.kernel, g.stride, g.dilation, g.padding};
    input_grad_scatter(gy.data<T>(), w.data<T>(), d, v, gx.data<T>());
  });
  return gx;
}

Tensor conv1d_weight_grad(const Tensor& x, const Tensor& gy, std::int64_t kernel, const Conv1dGeometry& g) {
  check_same_dtype(x, gy, "conv1d_weight_grad");
  if (x.rank() != 3 || gy.rank() != 3 || x.shape()[0] != gy.shape()[0])
    fail("[conv1d_weight_grad] input {} does not match gradient {}", x.shape().str(), gy.shape().str());
  ConvDims d = dims_of(x.shape(), Shape{kernel, x.shape()[2], gy.shape()[2]}, g);
  if (gy.shape()[1] != d.out_length)
    fail("[conv1d_weight_grad] gradient {} has {} frames, the convolution gives {}", gy.shape().str(), gy.shape()[1], d.out_length);
  const Window v{d.length, d.cin, d.kernel, g.stride, g.dilation, g.padding};
  const std::int64_t width = v.width(), work = d.batch * d.out_length * width * d.cout;
  Blocks blocks(d.batch, d.out_length);
  const std::int64_t chunks = work < kMinParallelWork ? 1 : std::min(kWeightGradChunks, blocks.count);
  Tensor partial = Tensor::empty(Shape{chunks, width, d.cout}, x.dtype());
  Tensor gw = Tensor::empty(Shape{d.kernel, d.cin, d.cout}, x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    run_tasks(chunks, work, [&](std::int64_t cb, std::int64_t ce) {
      Tensor scratch = Tensor::empty(Shape{kBoundaryRows, width}, x.dtype());
      for (std::int64_t c = cb; c < ce; ++c) {
        T* acc = partial.data<T>() + c * width * d.cout;
        std::fill_n(acc, width * d.cout, T(0));
        for (std::int64_t i = blocks.count * c / chunks; i < blocks.count * (c + 1) / chunks; ++i) {
          Block blk = blocks[i];
          const T* gys = gy.data<T>() + blk.seq * d.out_length * d.cout;
          // acc[K·Cin, Cout] += windowsᵀ · gy: A is the window matrix read transposed.
          for_window_pieces(x.data<T>() + blk.seq * d.length * d.cin, v, blk.begin, blk.end, scratch.data<T>(),
                            [&](const Piece<T>& p) {
                              gemm_unpacked(p.cols, d.cout, p.rows, StridedA<T>{p.data, 1, p.row_step}, gys + p.t * d.cout,
                                            d.cout, acc + p.col * d.cout, d.cout);
                            });
        }
      }
    });
    ArrayMap<T> sum(gw.data<T>(), width * d.cout);
    sum = ConstArrayMap<T>(partial.data<T>(), width * d.cout);
    for (std::int64_t c = 1; c < chunks; ++c) sum += ConstArrayMap<T>(partial.data<T>() + c * width * d.cout, width * d.cout);
  });
  return gw;
}

}  // namespace mograd
