#pragma once
// The mean pose, the trivial editor and fill the chapter 5 and 6 evaluations score beside
// their methods: every frame the mean of the takes scored, the best constant pose.
#include <cstdint>
#include <vector>

#include "tensor/tensor.h"
#include "train/data/sequence.h"

namespace mograd {

// The mean over every frame of the takes' clean tracks, per channel → [C] float32.
Tensor mean_pose(const std::vector<Sequence>& takes);

// `pose` [C] at every one of T frames → [T, C].
Tensor held_pose(const Tensor& pose, std::int64_t T);

}  // namespace mograd
