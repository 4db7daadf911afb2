#include "train/eval/smoothing.h"

#include <cmath>
#include <vector>

#include "tensor/error.h"

namespace mograd {
namespace {

void check_curves(const Tensor& x, const char* op) {
  if (x.rank() != 2) fail("[{}] expected curves [T, C], got {}", op, x.shape().str());
}

}  // namespace

Tensor exponential_smoothing(const Tensor& x_in, double gamma) {
  check_curves(x_in, "exponential_smoothing");
  if (!(gamma > 0.0 && gamma <= 1.0)) fail("[exponential_smoothing] γ must be in (0, 1], got {}", gamma);
  Tensor x = x_in.to(Dtype::f64), y = Tensor::empty(x.shape(), Dtype::f64);
  const std::int64_t T = x.shape()[0], C = x.shape()[1];
  const double* in = x.data<double>();
  double* out = y.data<double>();
  for (std::int64_t c = 0; c < C && T > 0; ++c) out[c] = in[c];
  for (std::int64_t t = 1; t < T; ++t)
    for (std::int64_t c = 0; c < C; ++c) out[t * C + c] = gamma * in[t * C + c] + (1.0 - gamma) * out[(t - 1) * C + c];
  return y.to(x_in.dtype());
}

Tensor gaussian_smoothing(const Tensor& x_in, double sigma) {
  check_curves(x_in, "gaussian_smoothing");
  if (!(sigma > 0.0)) fail("[gaussian_smoothing] σ must be positive, got {}", sigma);
  Tensor x = x_in.to(Dtype::f64), y = Tensor::zeros(x.shape(), Dtype::f64);
  const std::int64_t T = x.shape()[0], C = x.shape()[1], R = static_cast<std::int64_t>(std::ceil(3.0 * sigma));
  std::vector<double> w(static_cast<std::size_t>(2 * R + 1));
  for (std::int64_t k = -R; k <= R; ++k) w[k + R] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
  const double* in = x.data<double>();
  double* out = y.data<double>();
  for (std::int64_t t = 0; t < T; ++t) {
    double norm = 0.0;
    for (std::int64_t k = std::max(-R, -t); k <= std::min(R, T - 1 - t); ++k) {
      norm += w[k + R];
      for (std::int64_t c = 0; c < C; ++c) out[t * C + c] += w[k + R] * in[(t + k) * C + c];
    }
    for (std::int64_t c = 0; c < C; ++c) out[t * C + c] /= norm;
  }
  return y.to(x_in.dtype());
}

double mean_squared_error(const Tensor& a, const Tensor& b) {
  check_same_shape(a, b, "mean_squared_error");
  std::vector<double> va = a.to_vector(), vb = b.to_vector();
  double s = 0.0;
  for (std::size_t i = 0; i < va.size(); ++i) s += (va[i] - vb[i]) * (va[i] - vb[i]);
  return va.empty() ? 0.0 : s / static_cast<double>(va.size());
}

}  // namespace mograd
