#include "train/models/masked_linear_base.h"

#include "tensor/error.h"

namespace mograd {
namespace {

template <class T>
void fill_runs(const T* x, const T* m, T* out, std::int64_t B, std::int64_t frames, std::int64_t N) {
  for (std::int64_t b = 0; b < B; ++b) {
    const T* xb = x + b * frames * N;
    const T* mb = m + b * frames;
    T* ob = out + b * frames * N;
    std::int64_t t = 0;
    while (t < frames) {
      if (mb[t] <= T(0.5)) {
        for (std::int64_t c = 0; c < N; ++c) ob[t * N + c] = xb[t * N + c];
        ++t;
        continue;
      }
      std::int64_t end = t;
      while (end < frames && mb[end] > T(0.5)) ++end;
      const std::int64_t before = t - 1, after = end;  // the kept frames either side, if any
      for (std::int64_t u = t; u < end; ++u) {
        for (std::int64_t c = 0; c < N; ++c) {
          T v = T(0);
          if (before >= 0 && after < frames) {
            const T s = static_cast<T>(u - before) / static_cast<T>(after - before);
            v = xb[before * N + c] + s * (xb[after * N + c] - xb[before * N + c]);
          } else if (before >= 0) {
            v = xb[before * N + c];
          } else if (after < frames) {
            v = xb[after * N + c];
          }
          ob[u * N + c] = v;
        }
      }
      t = end;
    }
  }
}

}  // namespace

Tensor masked_linear_base(const Tensor& masked, const Tensor& mask) {
  if (masked.rank() != 3 || mask.rank() != 3 || mask.shape()[0] != masked.shape()[0] ||
      mask.shape()[1] != masked.shape()[1] || mask.shape()[2] != 1)
    fail("[inpaint] the linear base needs the masked animation [B, T, N] and its mask [B, T, 1], got {} and {}",
         masked.shape().str(), mask.shape().str());
  if (mask.dtype() != masked.dtype()) fail("[inpaint] the linear base needs the mask in the animation's dtype");
  const Tensor &x = masked, &m = mask;
  Tensor out = Tensor::empty(masked.shape(), masked.dtype());
  const std::int64_t B = masked.shape()[0], frames = masked.shape()[1], N = masked.shape()[2];
  if (masked.dtype() == Dtype::f64)
    fill_runs(x.data<double>(), m.data<double>(), out.data<double>(), B, frames, N);
  else
    fill_runs(x.data<float>(), m.data<float>(), out.data<float>(), B, frames, N);
  return out;
}

}  // namespace mograd
