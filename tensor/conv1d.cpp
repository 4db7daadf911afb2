#include "tensor/conv1d.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include "tensor/eigen_map.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"
#include "tensor/tile_gemm.h"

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
// The work is cut into blocks of output frames of one sequence, from the shapes alone, and
// each output value is computed inside one task in a fixed order; the weight gradient's
// sum over the batch is cut into fixed chunks added in a fixed order. So results are
// bit-identical at any thread count.

// At most this many output frames per block, so that long sequences (or a batch of one)
// still give the team several blocks.
constexpr std::int64_t kFrameBlock = 256;
// Below this much work (multiply-adds) the kernels stay serial: waking the team costs more.
// At or above it they run inside our own team even for a single block, since inside a
// parallel region Eigen's GEMMs (used for narrow outputs) are single-threaded; a threaded
// Eigen GEMM blocks its inner dimension differently and rounds differently. Eigen threads
// a GEMM only above 2 × 50000 multiply-adds (its kMinTaskSize), so below this no GEMM is.
constexpr std::int64_t kMinParallelWork = 100000;
// Frames whose window hangs over an end of the sequence are copied (im2col) this many at a
// time into a small scratch buffer; there are about padding / stride of them at each end.
constexpr std::int64_t kBoundaryRows = 32;
// The weight gradient sums over every block of the batch in this many fixed chunks (one
// partial sum each, added in chunk order). 8 keeps 1, 2, 4 or 8 threads balanced.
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

// ---- The products ---------------------------------------------------------------------------
//
// A convolution is a product of its window matrix with the weights. The window matrix is
// read in place (tensor/tile_gemm.h's StridedA: row t starts stride·channels after row
// t − 1), never copied: packing it, as Eigen's GEMM would, cost about a fifth of the step.

// The same product through Eigen's GEMM, for A with row or depth stride 1.
template <class T>
void gemm_eigen(std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b, std::int64_t ldb, T* c,
                std::int64_t ldc) {
  using ColStridedMap = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>, 0, Eigen::OuterStride<>>;
  Eigen::Map<RowMatrix<T>, 0, Eigen::OuterStride<>> C(c, m, n, Eigen::OuterStride<>(ldc));
  ConstStridedMatrixMap<T> B(b, depth, n, Eigen::OuterStride<>(ldb));
  if (a.depth == 1) C.noalias() += ConstStridedMatrixMap<T>(a.data, m, depth, Eigen::OuterStride<>(a.row)) * B;
  else C.noalias() += ColStridedMap(a.data, m, depth, Eigen::OuterStride<>(a.depth)) * B;
}

// C [m × n] += A [m × depth] · B [depth × n] for A a window matrix (depth stride 1) or its
// transpose (row stride 1). tile_gemm takes the whole packets of columns; the
// last n mod P columns (all of them when n < P, as for a conv with few channels) go to
// Eigen, which vectorises them along another dimension where the kernel would be scalar.
template <class T>
void gemm_add(std::int64_t m, std::int64_t n, std::int64_t depth, StridedA<T> a, const T* b, std::int64_t ldb, T* c,
              std::int64_t ldc) {
  constexpr std::int64_t P = Eigen::internal::packet_traits<T>::size;
  const std::int64_t whole = n / P * P;
  if (whole > 0) tile_gemm<T>(Into::chain, m, whole, depth, a, b, ldb, c, ldc);
  if (whole < n) gemm_eigen(m, n - whole, depth, a, b + whole, ldb, c + whole, ldc);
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

// Splits output frames [t0, t1) of one sequence in two. Frames whose window lies inside
// the sequence go to in_place(piece) as pieces of the window matrix read in place (row t
// starts stride·channels after row t − 1; with dilation 1 a window is one contiguous run,
// otherwise each tap is its own piece). The few frames at the ends, whose windows need
// zeros, go to at_ends(begin, end) as ranges.
template <class T, class InPlace, class AtEnds>
void split_windows(const T* x, const Window& v, std::int64_t t0, std::int64_t t1, InPlace in_place, AtEnds at_ends) {
  auto [lo, hi] = v.inside(t0, t1);
  if (lo < hi) {
    const T* start = x + v.first(lo) * v.channels;
    const std::int64_t step = v.stride * v.channels;
    if (v.dilation == 1) {
      in_place(Piece<T>{start, hi - lo, v.width(), step, lo, 0});
    } else {
      for (std::int64_t k = 0; k < v.kernel; ++k)
        in_place(Piece<T>{start + k * v.dilation * v.channels, hi - lo, v.channels, step, lo, k * v.channels});
    }
  }
  if (t0 < lo) at_ends(t0, lo);
  if (hi < t1) at_ends(hi, t1);
}

// What correlate does to each block of output rows once they are complete: nothing, or an
// activation applied while the block is still in cache.
struct NoEpilogue {
  template <class T> void operator()(T*, std::int64_t) const {}
};
struct EluEpilogue {
  double alpha;
  template <class T> void operator()(T* rows, std::int64_t n) const { elu_values(rows, rows, n, alpha); }
};

// Frames at the ends of the sequences for correlate: their windows (with zeros) are gathered
// from many sequences until kBoundaryRows of them make one GEMM into a scratch copy of their
// output rows, which then go back into place. A GEMM per frame (one row: its register tile
// a sixth full, loading a row of w per multiply-add) cost ~5 % of a U-Net step.
template <class T> class EndWindows {
 public:
  EndWindows(std::int64_t width, std::int64_t cout)
      : width_(width), cout_(cout), buffer_(Tensor::empty(Shape{kBoundaryRows, width + cout}, dtype_of<T>())),
        out_(static_cast<std::size_t>(kBoundaryRows)) {}

  // Gathers output frame t of sequence x, whose output row `out` holds what the GEMM adds to.
  template <class Epilogue> void add(const T* x, const Window& v, std::int64_t t, T* out, const T* w, const Epilogue& epilogue) {
    v.copy(x, t, t + 1, windows() + count_ * width_);
    std::copy_n(out, cout_, rows() + count_ * cout_);
    out_[static_cast<std::size_t>(count_)] = out;
    if (++count_ == kBoundaryRows) flush(w, epilogue);
  }
  // rows += windows · w over the gathered frames, then each row to its place, through the epilogue.
  template <class Epilogue> void flush(const T* w, const Epilogue& epilogue) {
    if (count_) gemm_add(count_, cout_, width_, StridedA<T>{windows(), width_, 1}, w, cout_, rows(), cout_);
    for (std::int64_t j = 0; j < count_; ++j) {
      T* out = out_[static_cast<std::size_t>(j)];
      std::copy_n(rows() + j * cout_, cout_, out);
      epilogue(out, cout_);
    }
    count_ = 0;
  }

 private:
  T* windows() { return buffer_.data<T>(); }
  T* rows() { return buffer_.data<T>() + kBoundaryRows * width_; }
  std::int64_t width_, cout_, count_ = 0;
  Tensor buffer_;
  std::vector<T*> out_;
};

// Blocks per task of correlate: enough for their end frames to fill a GEMM, few enough for
// 8 tasks. From the shapes alone, so that which end frames share a GEMM (and so, for the
// columns Eigen computes, its blocking) does not depend on the thread count.
std::int64_t blocks_per_task(std::int64_t blocks) { return std::clamp<std::int64_t>(blocks / 8, 1, kBoundaryRows / 2); }

// y[s, t, :] = bias + Σ_k x_s[window tap k of frame t] · w[k]  for `batch` sequences x_s read
// through `v`, with w [K·C, cout] and y [batch, out_length, cout]; bias may be null; then
// epilogue(rows, n) on each block's n values. Both the forward pass and (for stride 1) the
// input gradient are this.
template <class T, class Epilogue = NoEpilogue>
void correlate(const T* x, std::int64_t batch, const Window& v, const T* w, std::int64_t cout, const T* bias, T* y,
               std::int64_t out_length, Epilogue epilogue = {}) {
  Blocks blocks(batch, out_length);
  const std::int64_t per_task = blocks_per_task(blocks.count), tasks = (blocks.count + per_task - 1) / per_task;
  run_tasks(tasks, batch * out_length * v.width() * cout, [&](std::int64_t b, std::int64_t e) {
    EndWindows<T> ends(v.width(), cout);
    for (std::int64_t i = b * per_task; i < std::min(blocks.count, e * per_task); ++i) {
      Block blk = blocks[i];
      const T* xs = x + blk.seq * v.length * v.channels;
      T* ys = y + blk.seq * out_length * cout;
      // The GEMMs add to the bias (or zero).
      auto rows = MatrixMap<T>(ys, out_length, cout).middleRows(blk.begin, blk.end - blk.begin);
      if (bias) rows.rowwise() = Eigen::Map<const Eigen::Matrix<T, 1, Eigen::Dynamic>>(bias, cout);
      else rows.setZero();
      auto product = [&](const Piece<T>& p) {
        gemm_add(p.rows, cout, p.cols, StridedA<T>{p.data, p.row_step, 1}, w + p.col * cout, cout, ys + p.t * cout,
                      cout);
      };
      split_windows(xs, v, blk.begin, blk.end, product, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t t = begin; t < end; ++t) ends.add(xs, v, t, ys + t * cout, w, epilogue);
      });
      const auto [lo, hi] = v.inside(blk.begin, blk.end);  // the end frames get theirs when flushed
      epilogue(ys + lo * cout, (hi - lo) * cout);
      if ((i + 1) % per_task == 0) ends.flush(w, epilogue);  // at a task's end, wherever the team cut
    }
    ends.flush(w, epilogue);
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

// Frames at the ends of the sequences for the weight gradient: their windows (with zeros)
// and gradient rows are gathered until kBoundaryRows of them make one GEMM; a GEMM per
// frame would read and write all of acc for a single multiply-add each.
template <class T> class EndFrames {
 public:
  EndFrames(std::int64_t width, std::int64_t cout)
      : width_(width), cout_(cout), buffer_(Tensor::empty(Shape{kBoundaryRows, width + cout}, dtype_of<T>())) {}

  // Gathers output frame t of sequence x (gradient row gy_row); flushes into acc when full.
  void add(const T* x, const Window& v, std::int64_t t, const T* gy_row, T* acc) {
    v.copy(x, t, t + 1, windows() + count_ * width_);
    std::copy_n(gy_row, cout_, grads() + count_ * cout_);
    if (++count_ == kBoundaryRows) flush(acc);
  }
  // acc [width, cout] += windowsᵀ · grads over the gathered frames.
  void flush(T* acc) {
    if (count_) gemm_add(width_, cout_, count_, StridedA<T>{windows(), 1, width_}, grads(), cout_, acc, cout_);
    count_ = 0;
  }

 private:
  T* windows() { return buffer_.data<T>(); }
  T* grads() { return buffer_.data<T>() + kBoundaryRows * width_; }
  std::int64_t width_, cout_, count_ = 0;
  Tensor buffer_;
};

}  // namespace

std::int64_t conv1d_output_length(std::int64_t length, std::int64_t kernel, const Conv1dGeometry& g) {
  std::int64_t span = g.dilation * (kernel - 1) + 1;
  std::int64_t room = length + 2 * g.padding - span;
  return room < 0 ? 0 : room / g.stride + 1;
}

namespace {

template <class Epilogue>
Tensor conv1d_forward_then(const Tensor& x, const Tensor& w, const Tensor& bias, const Conv1dGeometry& g, Epilogue epilogue) {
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
              d.out_length, epilogue);
  });
  return y;
}

}  // namespace

Tensor conv1d_forward(const Tensor& x, const Tensor& w, const Tensor& bias, const Conv1dGeometry& g) {
  return conv1d_forward_then(x, w, bias, g, NoEpilogue{});
}

Tensor conv1d_elu_forward(const Tensor& x, const Tensor& w, const Tensor& bias, const Conv1dGeometry& g, double alpha) {
  return conv1d_forward_then(x, w, bias, g, EluEpilogue{alpha});
}

Tensor conv1d_input_grad(const Tensor& gy, const Tensor& w, std::int64_t length, const Conv1dGeometry& g) {
  check_same_dtype(gy, w, "conv1d_input_grad");
  if (gy.rank() != 3 || w.rank() != 3 || gy.shape()[2] != w.shape()[2])
    fail("[conv1d_input_grad] gradient {} does not match weight {}", gy.shape().str(), w.shape().str());
  ConvDims d = dims_of(Shape{gy.shape()[0], length, w.shape()[1]}, w.shape(), g);
  if (gy.shape()[1] != d.out_length)
    fail("[conv1d_input_grad] gradient {} has {} frames, the convolution gives {}", gy.shape().str(), gy.shape()[1], d.out_length);
  Tensor gx = Tensor::empty(Shape{d.batch, d.length, d.cin}, gy.dtype());
  dispatch(gy.dtype(), [&](auto tag) {
    using T = decltype(tag);
    // With stride 1 the input gradient is itself a correlation, of gy with the kernel
    // flipped in time and transposed per tap:
    //   gx[s] = Σ_k gy[s + k·dilation − q] · w[K−1−k]ᵀ,   q = (K−1)·dilation − padding,
    // with gy zero outside its frames: the forward GEMM on gy, no scatter. Its GEMM has
    // Cin columns, though: with fewer than a packet of them and more output channels, the
    // scatter form (whose GEMM reads gy itself, not its K times wider windows) is cheaper.
    const bool narrow = d.cin < Eigen::internal::packet_traits<T>::size && d.cin < d.cout;
    if (g.stride == 1 && !narrow) {
      Tensor wf = flipped_transposed(w);
      const Window v{d.out_length, d.cout, d.kernel, 1, g.dilation, (d.kernel - 1) * g.dilation - g.padding};
      correlate(gy.data<T>(), d.batch, v, wf.data<T>(), d.cin, static_cast<const T*>(nullptr), gx.data<T>(), d.length);
    } else {
      const Window v{d.length, d.cin, d.kernel, g.stride, g.dilation, g.padding};
      input_grad_scatter(gy.data<T>(), w.data<T>(), d, v, gx.data<T>());
    }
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
      EndFrames<T> ends(width, d.cout);
      for (std::int64_t c = cb; c < ce; ++c) {
        T* acc = partial.data<T>() + c * width * d.cout;
        std::fill_n(acc, width * d.cout, T(0));
        for (std::int64_t i = blocks.count * c / chunks; i < blocks.count * (c + 1) / chunks; ++i) {
          Block blk = blocks[i];
          const T* xs = x.data<T>() + blk.seq * d.length * d.cin;
          const T* gys = gy.data<T>() + blk.seq * d.out_length * d.cout;
          // acc [K·Cin, Cout] += windowsᵀ · gy: A is the window matrix read transposed.
          auto product = [&](const Piece<T>& p) {
            gemm_add(p.cols, d.cout, p.rows, StridedA<T>{p.data, 1, p.row_step}, gys + p.t * d.cout, d.cout,
                          acc + p.col * d.cout, d.cout);
          };
          split_windows(xs, v, blk.begin, blk.end, product, [&](std::int64_t begin, std::int64_t end) {
            for (std::int64_t t = begin; t < end; ++t) ends.add(xs, v, t, gys + t * d.cout, acc);
          });
        }
        ends.flush(acc);
      }
    });
    ArrayMap<T> sum(gw.data<T>(), width * d.cout);
    sum = ConstArrayMap<T>(partial.data<T>(), width * d.cout);
    for (std::int64_t c = 1; c < chunks; ++c) sum += ConstArrayMap<T>(partial.data<T>() + c * width * d.cout, width * d.cout);
  });
  return gw;
}

}  // namespace mograd
