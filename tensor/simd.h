#pragma once
// The SIMD packets every hand-written kernel uses: Eigen's packet type for the build's
// instruction set (16 floats with AVX-512, 8 with AVX2, 4 with SSE2), how many vector
// registers that set has (the register tiles are sized from it), and the few helpers the
// kernels share. One place, so that a kernel's tile and its partial loads mean the same
// thing on every ISA the build may target (CMakeLists.txt's MOGRAD_ARCH).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mograd::simd {

namespace ei = Eigen::internal;

template <class T> using Packet = typename ei::packet_traits<T>::type;
template <class T> inline constexpr int kLanes = ei::packet_traits<T>::size;
// 32 with AVX-512, 16 with AVX2 or SSE2.
inline constexpr int kVectorRegisters = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS;
#if defined(__FMA__)
inline constexpr bool kFusedMultiplyAdd = true;
#else
inline constexpr bool kFusedMultiplyAdd = false;
#endif

// a·b + c with the rounding of ei::pmadd on the same build (one rounding with FMA, two
// without), so a scalar tail computes the same bits as a packet lane.
template <class T> inline T madd(T a, T b, T c) {
  if constexpr (kFusedMultiplyAdd) return std::fma(a, b, c);
  else return a * b + c;
}

// The first m ≤ L elements at p, zeros after them: a partial packet goes through the same
// packet code as a whole one, so an element's value never depends on where a range starts.
template <class T> inline Packet<T> load_first(const T* p, std::int64_t m) {
  if (m == kLanes<T>) return ei::ploadu<Packet<T>>(p);
  alignas(64) T v[kLanes<T>] = {};
  std::copy_n(p, m, v);
  return ei::pload<Packet<T>>(v);
}
template <class T> inline void store_first(T* p, const Packet<T>& x, std::int64_t m) {
  if (m == kLanes<T>) return ei::pstoreu(p, x);
  alignas(64) T v[kLanes<T>];
  ei::pstore(v, x);
  std::copy_n(v, m, p);
}

// The name of the packet instruction set the build compiled for.
constexpr const char* packet_isa() {
#if defined(EIGEN_VECTORIZE_AVX512)
  return "AVX-512";
#elif defined(EIGEN_VECTORIZE_AVX2) && defined(EIGEN_VECTORIZE_FMA)
  return "AVX2+FMA";
#elif defined(EIGEN_VECTORIZE_AVX)
  return "AVX";
#elif defined(EIGEN_VECTORIZE_SSE2)
  return "SSE2";
#else
  return "scalar";
#endif
}

}  // namespace mograd::simd
