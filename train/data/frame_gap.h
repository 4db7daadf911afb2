#pragma once
// A run of erased frames of a take: what chapter 6's models fill and its baselines
// interpolate (train/models/inpaint_apply.h, train/eval/gap_interpolation.h).
#include <cstdint>

namespace mograd {

struct FrameGap {
  std::int64_t begin = 0, end = 0;  // erased frames [begin, end)
  std::int64_t frames() const { return end - begin; }
};

}  // namespace mograd
