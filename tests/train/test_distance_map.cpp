// DistanceMap: a rig's distances as functions of the weights — the smoothed Euclidean
// length, restriction to distances and channels, the linearisation, and the parts a model
// file stores.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/engine.h"
#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"
#include "train/face/rig.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

// Two landmarks, two channels and their corrective: channel 0 moves vertex 1 along x,
// channel 1 along y, both together add z. Distances: x, Euclidean, y.
DistanceMap toy_map() {
  const Tensor neutral = Tensor::from({0, 0, 0, 0.5, 0, 0}, {2, 3});
  const Tensor deltas = Tensor::from({0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0}, {2, 2, 3});
  const Tensor corrective = Tensor::from({0, 0, 0, 0, 0, 2}, {1, 2, 3});
  const std::vector<RigDistance> distances = {{"dx", 0, 1, 'x', "loss"}, {"length", 0, 1, 'e', "loss"}, {"dy", 0, 1, 'y', "loss"}};
  return DistanceMap(neutral, deltas, {{0, 1}}, corrective, distances, {0, 1, 2});
}

TEST(DistanceMap, MeasuresAxisAndSmoothedEuclideanDistances) {
  const DistanceMap m = toy_map();
  EXPECT_EQ(m.num_channels(), 2);
  EXPECT_EQ(m.num_distances(), 3);
  EXPECT_FALSE(m.is_linear());
  const Tensor w = Tensor::from({0.5, 0.25, 1.0, 1.0}, {2, 2}, Dtype::f64);
  const Tensor d = m(w);
  const double eps = kEuclideanSmoothing;
  // Frame 0: u = (1, 0.25, 2 · 0.125); frame 1: u = (1.5, 1, 2).
  const double l0 = std::sqrt(1 + 0.0625 + 0.0625 + eps * eps) - eps, l1 = std::sqrt(2.25 + 1 + 4 + eps * eps) - eps;
  const std::vector<double> want = {1.0, l0, 0.25, 1.5, l1, 1.0};
  const std::vector<double> got = d.to_vector();
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << i;
  EXPECT_LT(max_abs_diff(m.relative(w), sub(d, m.at_neutral().to(Dtype::f64))), 1e-12);
  EXPECT_NEAR(m.at_neutral().at({1}), std::sqrt(0.25 + eps * eps) - eps, 1e-6);  // within ε of |u| = 0.5
}

// The smoothed length is differentiable at u = 0 to second order (where |u| is not).
TEST(DistanceMap, TheEuclideanLengthIsSmoothAtZero) {
  const Tensor neutral = Tensor::zeros({2, 3});
  const Tensor deltas = Tensor::from({0, 0, 0, 1, 0.5, 0, 0, 0, 0, 0, 1, -1}, {2, 2, 3});
  const DistanceMap m(neutral, deltas, {}, Tensor(), {{"length", 0, 1, 'e', "loss"}}, {0});
  const VarFunction f = [&](const std::vector<Var>& in) { return m(in[0]); };
  for (const Tensor& w : {Tensor::zeros({1, 2}, Dtype::f64), random_tensor({3, 2}, 2, -1.0, 1.0, Dtype::f64)}) {
    EXPECT_TRUE(gradcheck(f, {w}).pass);
    Generator gen(1);
    const GradcheckResult second = gradgradcheck(f, {w}, gen);
    EXPECT_TRUE(second.pass) << second.detail;
  }
  EXPECT_EQ(m(Tensor::zeros({1, 2})).at({0, 0}), 0.0f);
}

TEST(DistanceMap, SelectionsAndTheLinearisationAgreeWithTheWholeMap) {
  const DistanceMap m = toy_map();
  const Tensor w = random_tensor({5, 2}, 3, 0.0, 1.0, Dtype::f64);
  const DistanceMap picked = m.select({2, 1});
  EXPECT_LT(max_abs_diff(picked(w), index_select(m(w), 1, {2, 1})), 1e-12);
  // Channel 1 held at 0: its corrective goes with it.
  const DistanceMap first = m.select_channels({0});
  EXPECT_TRUE(first.correctives().empty());
  Tensor w0 = w.clone();
  for (std::int64_t t = 0; t < 5; ++t) w0.data<double>()[t * 2 + 1] = 0.0;
  EXPECT_LT(max_abs_diff(first(index_select(w, 1, {0})), m(w0)), 1e-12);
  // The Jacobian at a pose, against the autograd gradient there.
  const Tensor pose = Tensor::from({0.3, 0.7}, {2});
  const DistanceCoefficients lin = m.linearisation_at(pose);
  EXPECT_LT(max_abs_diff(lin.d0, m(pose).to(Dtype::f32)), 1e-6);
  for (std::int64_t k = 0; k < 3; ++k) {
    const Var x(pose.to(Dtype::f64).reshape({1, 2}), true);
    const Tensor g = grad({sum(slice(m(x), 1, k, k + 1))}, {x})[0].value();
    for (std::int64_t c = 0; c < 2; ++c) EXPECT_NEAR(lin.a.at({c, k}), g.at({0, c}), 1e-6) << k << " " << c;
  }
}

TEST(DistanceMap, ItsPartsRebuildIt) {
  const DistanceMap m = toy_map();
  const DistanceMap back(m.offset(), m.basis(), m.corrective_basis(), m.correctives(), m.euclidean(), m.num_distances());
  const Tensor w = random_tensor({4, 2}, 5, 0.0, 1.0, Dtype::f32);
  EXPECT_EQ(max_abs_diff(back(w), m(w)), 0.0);
  const DistanceMap lin = DistanceMap::linear(Tensor::from({1, 2}, {2}), Tensor::from({1, 0, 0, 3}, {2, 2}));
  EXPECT_TRUE(lin.is_linear());
  EXPECT_LT(max_abs_diff(lin(w), add(matmul(w, Tensor::from({1, 0, 0, 3}, {2, 2})), Tensor::from({1, 2}, {2}))), 1e-6);
  EXPECT_NE(error_of([&] { DistanceMap(m.offset(), m.basis(), Tensor(), m.correctives(), m.euclidean(), 3); })
                .find("corrective basis must be [1, 5]"),
            std::string::npos);
  EXPECT_NE(error_of([&] { DistanceMap(Tensor::zeros({7}), Tensor::zeros({2, 7}), Tensor(), {}, {2, 1}, 3); })
                .find("ascending"),
            std::string::npos);
  EXPECT_NE(error_of([&] { m(Tensor::zeros({4, 3})); }).find("[distance map] expects weights [..., C] with C = 2"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
