#pragma once
// Resampling along time for sequences [B, T, C]: MaxPool1D down, Upsample1D up.
// Both are composites of differentiable Var ops (slice/reshape/max, index_select/expand and
// constant-weighted sums), so they are differentiable to any order with nothing new to test
// in autograd.
//
// MaxPool1D(kernel, stride = kernel):
//   y[b, t, c] = max_{0 <= j < kernel} x[b, t·stride + j, c],  Tout = ⌊(T − kernel) / stride⌋ + 1
//   As PyTorch's nn.MaxPool1d (no padding, ceil_mode false), a length that the windows do
//   not tile is floored: the trailing T − ((Tout − 1)·stride + kernel) frames are dropped
//   (T = 7, kernel = stride = 2 gives 3 frames, frame 6 unused). T < kernel is an error.
//   The gradient goes to the first maximum of each window (ties: the earliest frame).
//
// Upsample1D(scale, mode): Tout = scale·T for an integer scale >= 1.
//   nearest: y[t] = x[⌊t / scale⌋]                               (nn.Upsample(mode='nearest'))
//   linear:  src = max(0, (t + 0.5) / scale − 0.5), i0 = ⌊src⌋, i1 = min(i0 + 1, T − 1),
//            λ = src − i0, y[t] = (1 − λ)·x[i0] + λ·x[i1]
//            (nn.Upsample(mode='linear', align_corners=False), edges clamped)
#include <vector>

#include "layers/module.h"

namespace mograd {

Var max_pool1d(const Var& x, std::int64_t kernel, std::int64_t stride);
std::int64_t max_pool1d_output_length(std::int64_t length, std::int64_t kernel, std::int64_t stride);

enum class UpsampleMode { nearest, linear };

Var upsample1d(const Var& x, std::int64_t scale, UpsampleMode mode);

// The source frames and weights of linear upsampling: y[t] = w0[t]·x[i0[t]] + w1[t]·x[i1[t]].
struct LinearUpsamplePlan {
  std::vector<std::int64_t> i0, i1;
  std::vector<double> w0, w1;
};
LinearUpsamplePlan linear_upsample_plan(std::int64_t length, std::int64_t scale);

class MaxPool1D : public UnaryModule {
 public:
  explicit MaxPool1D(std::int64_t kernel, std::int64_t stride = 0);  // stride 0 means stride = kernel
  Var forward(const Var& x) override { return max_pool1d(x, kernel_, stride_); }
  std::string describe() const override;
  std::int64_t kernel_size() const { return kernel_; }
  std::int64_t stride() const { return stride_; }

 private:
  std::int64_t kernel_, stride_;
};

class Upsample1D : public UnaryModule {
 public:
  explicit Upsample1D(std::int64_t scale = 2, UpsampleMode mode = UpsampleMode::nearest);
  Var forward(const Var& x) override { return upsample1d(x, scale_, mode_); }
  std::string describe() const override;
  std::int64_t scale() const { return scale_; }
  UpsampleMode mode() const { return mode_; }

 private:
  std::int64_t scale_;
  UpsampleMode mode_;
};

}  // namespace mograd
