#include "train/eval/mean_pose.h"

#include <algorithm>

#include "tensor/error.h"

namespace mograd {

Tensor mean_pose(const std::vector<Sequence>& takes) {
  if (takes.empty()) fail("[eval] the mean pose of no takes");
  const std::int64_t C = takes.front().clean.shape()[1];
  std::vector<double> sum(static_cast<std::size_t>(C), 0.0);
  std::int64_t frames = 0;
  for (const Sequence& s : takes) {
    const float* x = s.clean.data<float>();
    for (std::int64_t i = 0; i < s.frames() * C; ++i) sum[i % C] += x[i];
    frames += s.frames();
  }
  Tensor pose = Tensor::zeros({C});
  for (std::int64_t c = 0; c < C; ++c)
    pose.data<float>()[c] = static_cast<float>(sum[c] / static_cast<double>(std::max<std::int64_t>(1, frames)));
  return pose;
}

Tensor held_pose(const Tensor& pose, std::int64_t T) {
  const std::int64_t C = pose.size(0);
  Tensor out = Tensor::empty({T, C});
  for (std::int64_t t = 0; t < T; ++t) std::copy_n(pose.data<float>(), C, out.data<float>() + t * C);
  return out;
}

}  // namespace mograd
