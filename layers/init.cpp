#include "layers/init.h"

#include <cmath>

namespace mograd {

Tensor uniform_init(const Shape& shape, double bound, Generator& gen, Dtype dtype) {
  return rand_uniform(shape, -bound, bound, gen, dtype);
}

Tensor kaiming_uniform(const Shape& shape, std::int64_t fan_in, Generator& gen, Dtype dtype) {
  const double a = std::sqrt(5.0);
  double gain = std::sqrt(2.0 / (1.0 + a * a));
  double bound = gain * std::sqrt(3.0 / static_cast<double>(fan_in));
  return uniform_init(shape, bound, gen, dtype);
}

Tensor fan_in_uniform(const Shape& shape, std::int64_t fan_in, Generator& gen, Dtype dtype) {
  return uniform_init(shape, 1.0 / std::sqrt(static_cast<double>(fan_in)), gen, dtype);
}

}  // namespace mograd
