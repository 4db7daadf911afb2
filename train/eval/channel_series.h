#pragma once
// Curves of a [T, N] track for svg_plot.h: one channel over a span of frames, and the
// span's frame numbers as the x axis (the commands that apply a model plot in frames, as
// their --mask and edit ranges are given).
#include <cstdint>
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

// Channel n of x [T, N] float32 over frames [lo, hi] (both included).
std::vector<double> channel_series(const Tensor& x, std::int64_t n, std::int64_t lo, std::int64_t hi);

// lo, lo + 1, ..., hi.
std::vector<double> frame_axis(std::int64_t lo, std::int64_t hi);

}  // namespace mograd
