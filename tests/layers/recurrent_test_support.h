#pragma once
// What the recurrent layers' tests share (test_lstm.cpp, test_gru.cpp): float64 samples,
// a run's values and its gradients wrt every leaf, and comparisons of two runs.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/module.h"
#include "tensor/ops_elementwise.h"

namespace mograd::recurrent_test {

inline constexpr Dtype f64 = Dtype::f64;

inline Tensor randn(Generator& g, const Shape& s, double scale = 1.0, Dtype dt = f64) {
  return mul_scalar(rand_normal(s, 0.0, 1.0, g, dt), scale);
}
inline Var leaf(Tensor t) { return Var(std::move(t), true); }

inline double sigmoid_d(double v) { return 1.0 / (1.0 + std::exp(-v)); }

// Values and gradients of one run: out, then d<out, probe>/d(leaf) for every leaf.
struct Outcome {
  Tensor out;
  std::vector<Tensor> grads;
};

inline Outcome evaluate(const std::function<Var()>& f, const std::vector<Var>& leaves, std::uint64_t probe_seed = 99) {
  Var out = f();
  Generator g(probe_seed);
  Var probe(randn(g, out.shape(), 1.0, out.dtype()));
  std::vector<Var> gs = grad({sum(out * probe)}, leaves, {}, {.allow_unused = true});
  Outcome o{out.value(), {}};
  for (std::size_t i = 0; i < gs.size(); ++i)
    o.grads.push_back(gs[i].defined() ? gs[i].value() : Tensor::zeros(leaves[i].shape(), leaves[i].dtype()));
  return o;
}

inline void expect_same(const Outcome& a, const Outcome& b, double tol, const std::vector<std::string>& names = {}) {
  ASSERT_EQ(a.out.shape(), b.out.shape());
  EXPECT_LE(max_abs_diff(a.out, b.out), tol) << "outputs";
  ASSERT_EQ(a.grads.size(), b.grads.size());
  for (std::size_t i = 0; i < a.grads.size(); ++i)
    EXPECT_LE(max_abs_diff(a.grads[i], b.grads[i]), tol) << "gradient " << (i < names.size() ? names[i] : std::to_string(i));
}

inline void expect_bitwise(const Outcome& a, const Outcome& b) {
  EXPECT_EQ(a.out.to_vector(), b.out.to_vector()) << "outputs";
  for (std::size_t i = 0; i < a.grads.size(); ++i) EXPECT_EQ(a.grads[i].to_vector(), b.grads[i].to_vector()) << "gradient " << i;
}

// The module's parameters, with their names, as the leaves to differentiate.
inline std::vector<Var> leaves_of(const Module& m, std::vector<std::string>& names, std::vector<Var> extra = {},
                           std::vector<std::string> extra_names = {}) {
  std::vector<Var> v = std::move(extra);
  names = std::move(extra_names);
  for (auto& [n, p] : m.named_parameters()) {
    v.push_back(p);
    names.push_back(n);
  }
  return v;
}

}  // namespace mograd::recurrent_test
