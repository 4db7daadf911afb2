#pragma once
// Where the first value that is not a number is in frames of channels, said the same way by
// every reader and writer of animation (datasets, CSV export, cleaned CSV rows): "nan at
// frame 7, channel 2 (jawOpen)". The writers refuse such a value before writing anything,
// since a file holding it is read back by none of mograd's readers and breaks most others.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

// The first value of `values` (rank 1: one per frame, or rank 2: [T, C], float32 or
// float64) that is not finite, as "nan at frame 7, channel 2 (jawOpen)" (the name when
// `channels` has one for it), or "" when every value is finite.
std::string first_non_finite_frame(const Tensor& values, const std::vector<std::string>& channels = {});
// The same over one frame's values (frame number `frame`): "inf at frame 4, channel 0 (jawOpen)".
std::string first_non_finite_in_frame(std::span<const float> values, const std::vector<std::string>& channels,
                                      std::int64_t frame);

}  // namespace mograd
