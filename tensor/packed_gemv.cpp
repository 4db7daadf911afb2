#include "tensor/packed_gemv.h"

#include <Eigen/Core>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "tensor/error.h"
#include "tensor/simd.h"

namespace mograd {
namespace {

namespace ei = Eigen::internal;
using Packet = simd::Packet<float>;
constexpr int kF32Lanes = simd::kLanes<float>;
// bf16 panels hold 16 columns a packet whatever the build: the width of AVX512_BF16's
// float32 accumulators.
constexpr int kBf16Lanes = 16;
// A panel's accumulators take half the vector registers (16 of AVX-512's 32, 8 of AVX2's
// 16), the rest holding the broadcast and the loaded (widened) weights: more would spill.
constexpr int kMaxF32Packets = simd::kVectorRegisters / 2;
constexpr int kMaxBf16Packets = simd::kVectorRegisters / 2 / (kBf16Lanes / kF32Lanes);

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
// AVX512_BF16's dot product of bf16 pairs, accumulated in float32.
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
// Every other build widens the weights on load: a bf16 value is the high half of a float32,
// so a 32-bit lane holding the pair (row 2q | row 2q+1 << 16) of one column gives row 2q as
// a float by a shift left of 16 and row 2q+1 by masking the low half off. Half the bytes
// are read, and the products and sums are float32 FMAs, one per row in order.
inline void widen_pairs(const std::uint16_t* pairs, Packet& even, Packet& odd) {
#if defined(__AVX512F__)
  const __m512i v = _mm512_loadu_si512(pairs);
  even = _mm512_castsi512_ps(_mm512_slli_epi32(v, 16));
  odd = _mm512_castsi512_ps(_mm512_and_si512(v, _mm512_set1_epi32(static_cast<int>(0xffff0000u))));
#elif defined(__AVX2__)
  const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pairs));
  even = _mm256_castsi256_ps(_mm256_slli_epi32(v, 16));
  odd = _mm256_castsi256_ps(_mm256_and_si256(v, _mm256_set1_epi32(static_cast<int>(0xffff0000u))));
#elif defined(__SSE2__)
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(pairs));
  even = _mm_castsi128_ps(_mm_slli_epi32(v, 16));
  odd = _mm_castsi128_ps(_mm_and_si128(v, _mm_set1_epi32(static_cast<int>(0xffff0000u))));
#else
  alignas(64) float e[kF32Lanes], o[kF32Lanes];
  for (int l = 0; l < kF32Lanes; ++l) {
    e[l] = from_bf16(pairs[2 * l]);
    o[l] = from_bf16(pairs[2 * l + 1]);
  }
  even = ei::pload<Packet>(e);
  odd = ei::pload<Packet>(o);
#endif
}

template <int P>
void bf16_panel(const std::uint16_t* w, const std::uint32_t* x_pairs, std::int64_t Q, float* out) {
  constexpr int F = P * kBf16Lanes / kF32Lanes;  // float packets in the panel
  Packet acc[F];
  for (int f = 0; f < F; ++f) acc[f] = ei::pset1<Packet>(0.f);
  for (std::int64_t q = 0; q < Q; ++q) {
    const Packet x0 = ei::pset1<Packet>(from_bf16(static_cast<std::uint16_t>(x_pairs[q])));
    const Packet x1 = ei::pset1<Packet>(from_bf16(static_cast<std::uint16_t>(x_pairs[q] >> 16)));
    const std::uint16_t* row = w + q * P * 2 * kBf16Lanes;
    for (int f = 0; f < F; ++f) {
      Packet even, odd;
      widen_pairs(row + f * 2 * kF32Lanes, even, odd);
      acc[f] = ei::pmadd(x0, even, acc[f]);
      acc[f] = ei::pmadd(x1, odd, acc[f]);
    }
  }
  for (int f = 0; f < F; ++f) ei::pstoreu(out + f * kF32Lanes, acc[f]);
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

const char* bf16_kernel_path() {
#if defined(__AVX512BF16__)
  return "AVX512_BF16 dot products";
#else
  return "widened to float32 on load";
#endif
}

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
  const std::int64_t max_packets = format == WeightFormat::f32 ? kMaxF32Packets : kMaxBf16Packets;
  for (std::int64_t left = (N_ + L - 1) / L, col0 = 0; left > 0;) {
    std::int64_t packets = max_packets;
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
