#pragma once
// Element types. float32 is the working type; float64 exists for gradient checks.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>

namespace mograd {

enum class Dtype : std::uint8_t { f32, f64 };

constexpr std::size_t dtype_size(Dtype d) { return d == Dtype::f32 ? 4 : 8; }
constexpr std::string_view dtype_name(Dtype d) { return d == Dtype::f32 ? "float32" : "float64"; }

template <class T> constexpr Dtype dtype_of();
template <> constexpr Dtype dtype_of<float>() { return Dtype::f32; }
template <> constexpr Dtype dtype_of<double>() { return Dtype::f64; }

// Calls f with a value of the C++ type behind d: dispatch(d, [&](auto tag) { using T = decltype(tag); ... }).
template <class F> decltype(auto) dispatch(Dtype d, F&& f) {
  if (d == Dtype::f32) return std::forward<F>(f)(float{});
  return std::forward<F>(f)(double{});
}

}  // namespace mograd
