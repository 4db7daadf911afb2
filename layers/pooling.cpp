#include "layers/pooling.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "autograd/ops.h"

namespace mograd {
namespace {

void check_sequence(const Var& x, const char* op) {
  if (x.rank() != 3) fail("[{}] expected a sequence [B, T, C], got {}", op, x.shape().str());
}

// A [T] column of per-frame weights, shaped [T, 1] to broadcast over [B, T, C].
Var frame_weights(const std::vector<double>& w, Dtype dtype) {
  return Var(Tensor::from(std::span<const double>(w), {static_cast<std::int64_t>(w.size()), 1}, dtype));
}

}  // namespace

std::int64_t max_pool1d_output_length(std::int64_t length, std::int64_t kernel, std::int64_t stride) {
  return length < kernel ? 0 : (length - kernel) / stride + 1;
}

Var max_pool1d(const Var& x, std::int64_t kernel, std::int64_t stride) {
  check_sequence(x, "max_pool1d");
  if (kernel < 1 || stride < 1) fail("[max_pool1d] kernel and stride must be positive, got {} and {}", kernel, stride);
  const std::int64_t B = x.shape()[0], T = x.shape()[1], C = x.shape()[2];
  const std::int64_t out = max_pool1d_output_length(T, kernel, stride);
  if (out < 1) fail("[max_pool1d] input {} has fewer frames than the kernel ({})", x.shape().str(), kernel);
  Var windows;  // [B, out, kernel, C]
  if (stride == kernel) {
    // Windows tile the time axis: drop the frames past the last window, then a free view.
    Var used = out * kernel == T ? x : slice(x, 1, 0, out * kernel);
    windows = reshape(used, {B, out, kernel, C});
  } else {
    // Overlapping or gapped windows: gather each window's frames in order.
    std::vector<std::int64_t> frames;
    frames.reserve(static_cast<std::size_t>(out * kernel));
    for (std::int64_t t = 0; t < out; ++t)
      for (std::int64_t j = 0; j < kernel; ++j) frames.push_back(t * stride + j);
    windows = reshape(index_select(x, 1, frames), {B, out, kernel, C});
  }
  return max(windows, {2});
}

LinearUpsamplePlan linear_upsample_plan(std::int64_t length, std::int64_t scale) {
  LinearUpsamplePlan p;
  const std::int64_t out = length * scale;
  const double ratio = 1.0 / static_cast<double>(scale);  // PyTorch uses 1/scale_factor when it is given
  for (std::int64_t t = 0; t < out; ++t) {
    double src = std::max(0.0, ratio * (static_cast<double>(t) + 0.5) - 0.5);
    auto i0 = static_cast<std::int64_t>(std::floor(src));
    i0 = std::min(i0, length - 1);
    std::int64_t i1 = std::min(i0 + 1, length - 1);
    double lambda = src - static_cast<double>(i0);
    p.i0.push_back(i0);
    p.i1.push_back(i1);
    p.w0.push_back(1.0 - lambda);
    p.w1.push_back(lambda);
  }
  return p;
}

Var upsample1d(const Var& x, std::int64_t scale, UpsampleMode mode) {
  check_sequence(x, "upsample1d");
  if (scale < 1) fail("[upsample1d] the scale factor must be a positive integer, got {}", scale);
  if (scale == 1) return x;
  const std::int64_t B = x.shape()[0], T = x.shape()[1], C = x.shape()[2];
  if (T < 1) fail("[upsample1d] input {} has no frames", x.shape().str());
  if (mode == UpsampleMode::nearest) {
    // Each frame repeated `scale` times: a broadcast copy, whose adjoint is a sum.
    return reshape(expand(reshape(x, {B, T, 1, C}), Shape{B, T, scale, C}), {B, T * scale, C});
  }
  LinearUpsamplePlan p = linear_upsample_plan(T, scale);
  return index_select(x, 1, p.i0) * frame_weights(p.w0, x.dtype()) + index_select(x, 1, p.i1) * frame_weights(p.w1, x.dtype());
}

MaxPool1D::MaxPool1D(std::int64_t kernel, std::int64_t stride) : kernel_(kernel), stride_(stride == 0 ? kernel : stride) {
  if (kernel_ < 1 || stride_ < 1) fail("[MaxPool1D] kernel and stride must be positive, got {} and {}", kernel, stride);
}

std::string MaxPool1D::describe() const {
  return stride_ == kernel_ ? fmt::format("MaxPool1D(kernel {})", kernel_) : fmt::format("MaxPool1D(kernel {}, stride {})", kernel_, stride_);
}

Upsample1D::Upsample1D(std::int64_t scale, UpsampleMode mode) : scale_(scale), mode_(mode) {
  if (scale < 1) fail("[Upsample1D] the scale factor must be a positive integer, got {}", scale);
}

std::string Upsample1D::describe() const {
  return fmt::format("Upsample1D(x{}, {})", scale_, mode_ == UpsampleMode::nearest ? "nearest" : "linear");
}

}  // namespace mograd
