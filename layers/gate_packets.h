#pragma once
// σ and tanh on SIMD packets, for the recurrent cells' fused gate math (lstm_kernels.cpp,
// gru_kernels.cpp).
#include <cmath>
#include <type_traits>

#include "tensor/simd.h"

namespace mograd {

// Why explicit packets: Eigen's array .tanh() on these maps compiled to a scalar tanhf loop
// (a third of the layer's time). float uses Eigen's fast rational
// approximations (a few ulp); double, kept for the gradient checks, the libm functions lane
// by lane. A partial packet (a unit range not a multiple of the width) goes through the same
// packet code on a zero-padded copy (simd::load_first), so an element's value never depends
// on where a range starts.
template <class T> struct GatePackets {
  using P = simd::Packet<T>;
  static constexpr int L = simd::kLanes<T>;
  static P sigmoid(const P& x) {
    if constexpr (std::is_same_v<T, float>) {
      return simd::ei::scalar_logistic_op<float>().packetOp(x);
    } else {
      return lanes(x, [](T v) { return T(1) / (T(1) + std::exp(-v)); });
    }
  }
  static P tanh(const P& x) {
    if constexpr (std::is_same_v<T, float>) {
      return simd::ei::ptanh(x);
    } else {
      return lanes(x, [](T v) { return std::tanh(v); });
    }
  }
  template <class F> static P lanes(const P& x, F f) {
    alignas(64) T v[L];
    simd::ei::pstore(v, x);
    for (int l = 0; l < L; ++l) v[l] = f(v[l]);
    return simd::ei::pload<P>(v);
  }
};

}  // namespace mograd
