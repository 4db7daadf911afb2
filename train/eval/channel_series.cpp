#include "train/eval/channel_series.h"

namespace mograd {

std::vector<double> channel_series(const Tensor& x, std::int64_t n, std::int64_t lo, std::int64_t hi) {
  const std::int64_t N = x.shape()[1];
  const float* p = x.data<float>();
  std::vector<double> y;
  for (std::int64_t t = lo; t <= hi; ++t) y.push_back(p[t * N + n]);
  return y;
}

std::vector<double> frame_axis(std::int64_t lo, std::int64_t hi) {
  std::vector<double> frames;
  for (std::int64_t t = lo; t <= hi; ++t) frames.push_back(static_cast<double>(t));
  return frames;
}

}  // namespace mograd
