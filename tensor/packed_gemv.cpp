#include "tensor/packed_gemv.h"

#include <Eigen/Core>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#if defined(__AVX512BF16__)
#include <immintrin.h>
#endif

#include "tensor/error.h"

namespace mograd {
namespace {

namespace ei = Eigen::internal;
using Packet = ei::packet_traits<float>::type;
constexpr int kF32Lanes = ei::packet_traits<float>::size;
// bf16 panels hold 16 columns a packet whatever the build: the width of AVX512_BF16's
// float32 accumulators.
constexpr int kBf16Lanes = 16;
constexpr int kMaxPackets = 16;  // 16 accumulators of the 32 vector registers

template <int P>
void f32_panel(const float* w, const float* x, std::int64_t K, float* out) {
  Packet acc[P];
  for (int p = 0; p < P; ++p) acc[p] = ei::pset1<Packet>(0.f);
  for (std::int64_t k = 0; k < K; ++k) {
    const Packet a = ei::pset1<Packet>(x[k]);
    const float* row = w + k * P * kF32Lanes;
    for (int p = 0; p < P; ++p) acc[p] = ei::pmadd(a, ei::ploadu<Packet>(row + p * kF32Lanes), acc[p]);
  }
  for (int p = 0; p < P; ++p) ei::pstoreu(out + p * kF32Lanes, acc[p]);
}

#if defined(__AVX512BF16__)
template <int P>
void bf16_panel(const std::uint16_t* w, const std::uint32_t* x_pairs, std::int64_t Q, float* out) {
  __m512 acc[P];
  for (int p = 0; p < P; ++p) acc[p] = _mm512_setzero_ps();
  for (std::int64_t q = 0; q < Q; ++q) {
    const __m512bh a = (__m512bh)_mm512_set1_epi32(static_cast<int>(x_pairs[q]));
    const std::uint16_t* row = w + q * P * 2 * kBf16Lanes;
    for (int p = 0; p < P; ++p)
      acc[p] = _mm512_dpbf16_ps(acc[p], (__m512bh)_mm512_loadu_si512(row + p * 2 * kBf16Lanes), a);
  }
  for (int p = 0; p < P; ++p) _mm512_storeu_ps(out + p * kBf16Lanes, acc[p]);
}
#else
template <int P>
void bf16_panel(const std::uint16_t* w, const std::uint32_t* x_pairs, std::int64_t Q, float* out) {
  float acc[P * kBf16Lanes] = {};
  for (std::int64_t q = 0; q < Q; ++q) {
    const float x0 = from_bf16(static_cast<std::uint16_t>(x_pairs[q])), x1 = from_bf16(x_pairs[q] >> 16);
    const std::uint16_t* row = w + q * P * 2 * kBf16Lanes;
    for (int i = 0; i < P * kBf16Lanes; ++i) acc[i] += x0 * from_bf16(row[2 * i]) + x1 * from_bf16(row[2 * i + 1]);
  }
  std::copy_n(acc, P * kBf16Lanes, out);
}
#endif

// A panel of `packets` (a power of two ≤ 16) through the kernel of that width.
template <template <int> class Kernel, class... Args>
void dispatch(std::int64_t packets, Args... args) {
  switch (packets) {
    case 16: return Kernel<16>::run(args...);
    case 8: return Kernel<8>::run(args...);
    case 4: return Kernel<4>::run(args...);
    case 2: return Kernel<2>::run(args...);
    case 1: return Kernel<1>::run(args...);
    default: fail("[packed_gemv] internal: a panel of {} packets", packets);
  }
}
template <int P> struct F32Panel {
  static void run(const float* w, const float* x, std::int64_t K, float* out) { f32_panel<P>(w, x, K, out); }
};
template <int P> struct Bf16Panel {
  static void run(const std::uint16_t* w, const std::uint32_t* x, std::int64_t Q, float* out) {
    bf16_panel<P>(w, x, Q, out);
  }
};

std::int64_t lanes_of(WeightFormat f) { return f == WeightFormat::f32 ? kF32Lanes : kBf16Lanes; }

}  // namespace

const char* weight_format_name(WeightFormat f) { return f == WeightFormat::f32 ? "f32" : "bf16"; }

std::uint16_t to_bf16(float v) {
  const std::uint32_t u = std::bit_cast<std::uint32_t>(v);
  if (std::isnan(v)) return static_cast<std::uint16_t>((u >> 16) | 0x40);  // stays a (quiet) NaN
  const std::uint32_t rounding = 0x7fff + ((u >> 16) & 1);                // to nearest, ties to even
  return static_cast<std::uint16_t>((u + rounding) >> 16);
}

float from_bf16(std::uint16_t b) { return std::bit_cast<float>(static_cast<std::uint32_t>(b) << 16); }

PackedMatrix::PackedMatrix(const Tensor& w, WeightFormat format) : format_(format) {
  if (w.rank() != 2 || w.dtype() != Dtype::f32)
    fail("[packed_gemv] expected a float32 [K, N] matrix, got {} {}", dtype_name(w.dtype()), w.shape().str());
  K_ = w.shape()[0];
  N_ = w.shape()[1];
  const std::int64_t L = lanes_of(format);
  const std::int64_t Kp = format == WeightFormat::bf16 ? (K_ + 1) / 2 * 2 : K_;  // bf16 rows go in pairs
  std::int64_t total = 0;
  for (std::int64_t left = (N_ + L - 1) / L, col0 = 0; left > 0;) {
    std::int64_t packets = kMaxPackets;
    while (packets > left) packets /= 2;
    panels_.push_back({col0, packets, total});
    total += Kp * packets * L;
    col0 += packets * L;
    left -= packets;
  }
  const float* src = w.data<float>();
  // Column j of row k, zero in the padding past N (and past K for bf16's last pair).
  auto at = [&](std::int64_t k, std::int64_t j) { return k < K_ && j < N_ ? src[k * N_ + j] : 0.f; };
  if (format == WeightFormat::f32) {
    f32_ = Tensor::empty({total});
    float* dst = f32_.data<float>();
    for (const Panel& p : panels_)
      for (std::int64_t k = 0; k < K_; ++k)
        for (std::int64_t c = 0; c < p.packets * L; ++c) dst[p.offset + k * p.packets * L + c] = at(k, p.col0 + c);
  } else {
    bf16_.resize(static_cast<std::size_t>(total));
    for (const Panel& p : panels_)
      for (std::int64_t q = 0; q < Kp / 2; ++q)
        for (std::int64_t c = 0; c < p.packets * L; ++c) {
          std::uint16_t* pair = &bf16_[static_cast<std::size_t>(p.offset + (q * p.packets * L + c) * 2)];
          pair[0] = to_bf16(at(2 * q, p.col0 + c));
          pair[1] = to_bf16(at(2 * q + 1, p.col0 + c));
        }
    x_pairs_.resize(static_cast<std::size_t>(Kp / 2));
  }
  out_ = Tensor::empty({(N_ + L - 1) / L * L});
}

std::int64_t PackedMatrix::bytes() const {
  return format_ == WeightFormat::f32 ? f32_.numel() * 4 : static_cast<std::int64_t>(bf16_.size()) * 2;
}

void PackedMatrix::multiply(const float* x, float* y, bool accumulate) const {
  float* out = out_.data<float>();
  if (format_ == WeightFormat::f32) {
    for (const Panel& p : panels_)
      dispatch<F32Panel>(p.packets, f32_.data<float>() + p.offset, x, K_, out + p.col0);
  } else {
    const std::int64_t Q = static_cast<std::int64_t>(x_pairs_.size());
    for (std::int64_t q = 0; q < Q; ++q) {
      const std::uint32_t lo = to_bf16(x[2 * q]), hi = 2 * q + 1 < K_ ? to_bf16(x[2 * q + 1]) : 0;
      x_pairs_[static_cast<std::size_t>(q)] = lo | hi << 16;
    }
    for (const Panel& p : panels_) dispatch<Bf16Panel>(p.packets, bf16_.data() + p.offset, x_pairs_.data(), Q, out + p.col0);
  }
  if (accumulate)
    for (std::int64_t j = 0; j < N_; ++j) y[j] += out[j];
  else
    std::memcpy(y, out, static_cast<std::size_t>(N_) * sizeof(float));
}

}  // namespace mograd
