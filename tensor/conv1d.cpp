#include "tensor/conv1d.h"

#include <cstring>

#include "tensor/eigen_map.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

struct ConvDims {
  std::int64_t batch, length, padded, out_length, cin, cout, kernel;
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
  return {x[0], x[1], x[1] + 2 * g.padding, out, x[2], w[2], w[0]};
}

Tensor padded(const Tensor& x, std::int64_t padding) { return padding ? pad(x, 1, padding, padding) : x; }

// Batches in parallel with single-threaded GEMMs when there are enough of them and enough
// work to pay for waking the team (tiny convolutions stay on one thread); otherwise one at a
// time with Eigen's threaded GEMM. `work` is the multiply-adds of one sequence.
template <class Body> void for_each_batch(std::int64_t batch, std::int64_t work, Body body) {
  constexpr std::int64_t kMinParallelWork = 1 << 18;
  std::int64_t grain = batch * work < kMinParallelWork ? batch + 1 : num_threads();
  parallel_for(batch, grain, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) body(i);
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
  Tensor xp = padded(x, g.padding);
  Tensor y = Tensor::empty(Shape{d.batch, d.out_length, d.cout}, x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* xs = xp.data<T>();
    const T* ws = w.data<T>();
    T* ys = y.data<T>();
    for_each_batch(d.batch, d.out_length * d.kernel * d.cin * d.cout, [&](std::int64_t b) {
      const T* xb = xs + b * d.padded * d.cin;
      MatrixMap<T> Y(ys + b * d.out_length * d.cout, d.out_length, d.cout);
      Eigen::OuterStride<> row_step(g.stride * d.cin);
      if (g.dilation == 1) {
        // Row t of this map is the K·Cin window of output frame t.
        ConstStridedMatrixMap<T> windows(xb, d.out_length, d.kernel * d.cin, row_step);
        Y.noalias() = windows * ConstMatrixMap<T>(ws, d.kernel * d.cin, d.cout);
      } else {
        Y.setZero();
        for (std::int64_t k = 0; k < d.kernel; ++k) {
          ConstStridedMatrixMap<T> tap(xb + k * g.dilation * d.cin, d.out_length, d.cin, row_step);
          Y.noalias() += tap * ConstMatrixMap<T>(ws + k * d.cin * d.cout, d.cin, d.cout);
        }
      }
      if (bias.defined()) Y.rowwise() += Eigen::Map<const Eigen::Matrix<T, 1, Eigen::Dynamic>>(bias.data<T>(), d.cout);
    });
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
  Tensor gxp = Tensor::zeros(Shape{d.batch, d.padded, d.cin}, gy.dtype());
  dispatch(gy.dtype(), [&](auto tag) {
    using T = decltype(tag);
    ConstMatrixMap<T> W(w.data<T>(), d.kernel * d.cin, d.cout);
    const T* gs = gy.data<T>();
    T* gx = gxp.data<T>();
    const std::int64_t window = d.kernel * d.cin;
    for_each_batch(d.batch, d.out_length * d.kernel * d.cin * d.cout, [&](std::int64_t b) {
      // Each output frame's gradient, spread back over its window, then added into place.
      RowMatrix<T> cols = ConstMatrixMap<T>(gs + b * d.out_length * d.cout, d.out_length, d.cout) * W.transpose();
      T* gxb = gx + b * d.padded * d.cin;
      for (std::int64_t t = 0; t < d.out_length; ++t)
        for (std::int64_t k = 0; k < d.kernel; ++k) {
          Segment<T>(gxb + (t * g.stride + k * g.dilation) * d.cin, d.cin) +=
              ConstSegment<T>(cols.data() + t * window + k * d.cin, d.cin);
        }
    });
  });
  return g.padding ? slice(gxp, 1, g.padding, g.padding + length) : gxp;
}

Tensor conv1d_weight_grad(const Tensor& x, const Tensor& gy, std::int64_t kernel, const Conv1dGeometry& g) {
  check_same_dtype(x, gy, "conv1d_weight_grad");
  if (x.rank() != 3 || gy.rank() != 3 || x.shape()[0] != gy.shape()[0])
    fail("[conv1d_weight_grad] input {} does not match gradient {}", x.shape().str(), gy.shape().str());
  ConvDims d = dims_of(x.shape(), Shape{kernel, x.shape()[2], gy.shape()[2]}, g);
  if (gy.shape()[1] != d.out_length)
    fail("[conv1d_weight_grad] gradient {} has {} frames, the convolution gives {}", gy.shape().str(), gy.shape()[1], d.out_length);
  Tensor xp = padded(x, g.padding);
  const std::int64_t window = d.kernel * d.cin, rows = d.batch * d.out_length;
  // im2col: one row per output frame of every sequence, so that the whole batch is one GEMM
  // with a long inner dimension (and a summation order fixed by the shapes).
  Tensor cols = Tensor::empty(Shape{rows, window}, x.dtype());
  Tensor gw = Tensor::empty(Shape{d.kernel, d.cin, d.cout}, x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* xs = xp.data<T>();
    T* cs = cols.data<T>();
    parallel_for(rows, 256, [&](std::int64_t s, std::int64_t e) {
      for (std::int64_t r = s; r < e; ++r) {
        std::int64_t b = r / d.out_length, t = r % d.out_length;
        const T* xb = xs + b * d.padded * d.cin;
        for (std::int64_t k = 0; k < d.kernel; ++k)
          std::memcpy(cs + r * window + k * d.cin, xb + (t * g.stride + k * g.dilation) * d.cin, sizeof(T) * d.cin);
      }
    });
    MatrixMap<T>(gw.data<T>(), window, d.cout).noalias() =
        ConstMatrixMap<T>(cs, rows, window).transpose() * ConstMatrixMap<T>(gy.data<T>(), rows, d.cout);
  });
  return gw;
}

}  // namespace mograd
