#pragma once
// Helpers shared by the optim/ tests.
#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <initializer_list>
#include <string>

#include "autograd/var.h"
#include "layers/module.h"
#include "tensor/error.h"
#include "tensor/tensor.h"

namespace mograd::test {

// A leaf that requires grad.
inline Var param(std::initializer_list<double> values, const Shape& shape, Dtype dtype = Dtype::f64) {
  return Var(Tensor::from(values, shape, dtype), true);
}

// Sets p's accumulated gradient by hand (what backward() would leave there).
inline void set_grad(Var p, const Tensor& g) {
  p.zero_grad();
  p.accumulate_grad(g);
}
inline void set_grad(const Var& p, std::initializer_list<double> values) {
  set_grad(p, Tensor::from(values, p.shape(), p.dtype()));
}
// A gradient no public call can leave (accumulate_grad and the engine check shapes): what
// an optimizer must still refuse rather than read out of bounds.
inline void force_malformed_grad(const Var& p, const Tensor& g) { p.impl()->grad = Var(g); }

// Same shape, dtype and bytes.
inline bool bit_equal(const Tensor& a, const Tensor& b) {
  return a.shape() == b.shape() && a.dtype() == b.dtype() && std::memcmp(a.raw(), b.raw(), a.nbytes()) == 0;
}

// A deep copy: a snapshot that later steps do not change.
inline StateDict clone_state(const StateDict& s) {
  StateDict out;
  for (const auto& [k, v] : s) out[k] = v.clone();
  return out;
}

// Runs f, expects a mograd::Error whose message contains every one of `parts`.
inline void expect_error(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "expected a mograd::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

}  // namespace mograd::test
