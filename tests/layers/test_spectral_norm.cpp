// SpectralNorm: the weight-matrix view, the power iteration and its persistent u, σ against
// the largest singular value from Eigen's SVD, train/eval behaviour, graphs that survive the
// in-place update of u, and a WGAN-GP penalty through SpectralNorm(Conv1D) + LeakyReLU +
// Linear checked against finite differences with respect to the critic's weights.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "autograd/engine.h"
#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "layers/spectral_norm.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

constexpr Dtype f64 = Dtype::f64;
using Matrix = Eigen::MatrixXd;

// PyTorch's weight_mat, written out: Conv1d [Cout, Cin, K] -> [Cout, Cin·K]; our conv weight
// is [K, Cin, Cout], so M(o, c·K + k) = w[k, c, o]. Linear: M(o, i) = w[i, o].
Matrix conv_matrix(const Tensor& w) {
  const std::int64_t K = w.shape()[0], Cin = w.shape()[1], Cout = w.shape()[2];
  Matrix m(Cout, Cin * K);
  for (std::int64_t k = 0; k < K; ++k)
    for (std::int64_t c = 0; c < Cin; ++c)
      for (std::int64_t o = 0; o < Cout; ++o) m(o, c * K + k) = w.at({k, c, o});
  return m;
}

Matrix linear_matrix(const Tensor& w) {
  Matrix m(w.shape()[1], w.shape()[0]);
  for (std::int64_t i = 0; i < w.shape()[0]; ++i)
    for (std::int64_t o = 0; o < w.shape()[1]; ++o) m(o, i) = w.at({i, o});
  return m;
}

double largest_singular_value(const Matrix& m) { return Eigen::JacobiSVD<Matrix>(m).singularValues()(0); }

Eigen::VectorXd as_vector(const Tensor& t) {
  std::vector<double> v = t.to_vector();
  return Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::shared_ptr<SpectralNorm> sn_conv(std::uint64_t seed, std::int64_t cin = 3, std::int64_t cout = 4) {
  Generator g(seed);
  auto conv = std::make_shared<Conv1D>(cin, cout, 3, g, Conv1DOptions{.stride = 2, .padding = 1, .dtype = f64});
  return std::make_shared<SpectralNorm>(conv, g);
}

TEST(SpectralNorm, TheWeightMatrixIsPyTorchsOutChannelsFirstView) {
  Tensor w = random_tensor({3, 2, 4}, 1);
  Tensor m = spectral_weight_matrix(w);
  ASSERT_EQ(m.shape(), (Shape{4, 6}));
  Matrix want = conv_matrix(w);
  for (std::int64_t o = 0; o < 4; ++o)
    for (std::int64_t j = 0; j < 6; ++j) EXPECT_EQ(m.at({o, j}), want(o, j));
  Tensor lw = random_tensor({5, 2}, 2);
  Tensor lm = spectral_weight_matrix(lw);
  ASSERT_EQ(lm.shape(), (Shape{2, 5}));
  for (std::int64_t o = 0; o < 2; ++o)
    for (std::int64_t i = 0; i < 5; ++i) EXPECT_EQ(lm.at({o, i}), lw.at({i, o}));
}

TEST(SpectralNorm, UAndVStartNormalisedFromTheSeed) {
  auto a = sn_conv(3), b = sn_conv(3);
  EXPECT_EQ(a->u().shape(), (Shape{4}));
  EXPECT_EQ(a->v().shape(), (Shape{9}));
  EXPECT_NEAR(as_vector(a->u()).norm(), 1.0, 1e-12);
  EXPECT_NEAR(as_vector(a->v()).norm(), 1.0, 1e-12);
  EXPECT_EQ(a->u().to_vector(), b->u().to_vector());
  std::vector<std::string> buffers, params;
  for (auto& [n, t] : a->named_buffers()) buffers.push_back(n);
  for (auto& [n, p] : a->named_parameters()) params.push_back(n);
  EXPECT_EQ(buffers, (std::vector<std::string>{"u", "v"}));
  EXPECT_EQ(params, (std::vector<std::string>{"layer.weight", "layer.bias"}));
}

TEST(SpectralNorm, OneUntrackedPowerIterationPerTrainingForward) {
  auto sn = sn_conv(4);
  Eigen::VectorXd u = as_vector(sn->u());
  Matrix m = conv_matrix(sn->weight().value());
  Var x(random_tensor({2, 8, 3}, 5));
  for (int step = 0; step < 3; ++step) {
    sn->forward(x);
    Eigen::VectorXd v = (m.transpose() * u).normalized();
    u = (m * v).normalized();
    for (Eigen::Index i = 0; i < u.size(); ++i) EXPECT_NEAR(sn->u().to_vector()[i], u(i), 1e-12);
    for (Eigen::Index i = 0; i < v.size(); ++i) EXPECT_NEAR(sn->v().to_vector()[i], v(i), 1e-12);
    EXPECT_NEAR(sn->sigma(), u.dot(m * v), 1e-12);
  }
}

TEST(SpectralNorm, SigmaConvergesToTheLargestSingularValue) {
  for (bool linear : {false, true}) {
    Generator g(6);
    std::shared_ptr<SpectralNorm> sn;
    Var x;
    if (linear) {
      sn = std::make_shared<SpectralNorm>(std::make_shared<Linear>(7, 5, g, LinearOptions{.dtype = f64}), g);
      x = Var(random_tensor({3, 7}, 7));
    } else {
      sn = sn_conv(6, 5, 8);
      x = Var(random_tensor({2, 16, 5}, 7));
    }
    {
      NoGradGuard no_grad;
      for (int i = 0; i < 200; ++i) sn->normalized_weight();  // a power iteration each (training mode)
    }
    const Tensor& w = sn->weight().value();
    Matrix m = linear ? linear_matrix(w) : conv_matrix(w);
    const double sigma_max = largest_singular_value(m);
    EXPECT_NEAR(sn->sigma(), sigma_max, 1e-8 * sigma_max) << (linear ? "Linear" : "Conv1D");
    // The normalised weight has spectral norm 1.
    Var w_sn = sn->normalized_weight();
    Matrix m_sn = linear ? linear_matrix(w_sn.value()) : conv_matrix(w_sn.value());
    EXPECT_NEAR(largest_singular_value(m_sn), 1.0, 1e-8) << (linear ? "Linear" : "Conv1D");
    // And the layer runs its own op with it.
    sn->eval();
    Var y = sn->forward(x);
    Var want = linear ? matmul(x, w_sn) + *sn->bias() : conv1d(x, w_sn, *sn->bias(), sn->conv()->geometry());
    EXPECT_LT(max_abs_diff(y.value(), want.value()), 1e-12);
  }
}

TEST(SpectralNorm, UPersistsInPlaceAndUpdatesInTrainingOnly) {
  auto sn = sn_conv(8);
  StateDict state = sn->state_dict();  // shares the buffers' storage
  Var x(random_tensor({2, 8, 3}, 9));
  const std::vector<double> u0 = sn->u().to_vector();
  sn->forward(x);
  const std::vector<double> u1 = sn->u().to_vector();
  EXPECT_NE(u1, u0);
  EXPECT_EQ(state.at("u").to_vector(), u1);  // updated in place, seen through the state dict
  sn->eval();
  const std::vector<double> v1 = sn->v().to_vector();
  for (int i = 0; i < 3; ++i) sn->forward(x);
  EXPECT_EQ(sn->u().to_vector(), u1);
  EXPECT_EQ(sn->v().to_vector(), v1);
  sn->train();
  sn->forward(x);
  EXPECT_NE(sn->u().to_vector(), u1);
}

TEST(SpectralNorm, TheTrainingGradientTreatsUAndVAsConstants) {
  // Training: iterate, then σ = uᵀWv with the new u, v. The gradient must be that of eval
  // with those same u, v: the iteration itself is not on the graph.
  auto sn = sn_conv(10);
  Var x(random_tensor({2, 8, 3}, 11));
  backward(sum(square(sn->forward(x))));
  std::vector<double> g_train = sn->weight().grad().value().to_vector();
  sn->zero_grad();
  sn->eval();
  backward(sum(square(sn->forward(x))));
  std::vector<double> g_eval = sn->weight().grad().value().to_vector();
  ASSERT_EQ(g_train.size(), g_eval.size());
  for (std::size_t i = 0; i < g_train.size(); ++i) EXPECT_NEAR(g_train[i], g_eval[i], 1e-12);
}

TEST(SpectralNorm, ARecordedGraphSurvivesLaterUpdatesOfU) {
  // D(real) then D(fake) in training: the second forward rewrites u, v in place; the first
  // graph must still differentiate with the u, v it was built with.
  auto sn = sn_conv(12);
  Var real(random_tensor({2, 8, 3}, 13)), fake(random_tensor({2, 8, 3}, 14));
  Var d_real = sum(square(sn->forward(real)));
  const Tensor u1 = sn->u().clone(), v1 = sn->v().clone();
  Var d_fake = sum(square(sn->forward(fake)));
  ASSERT_NE(sn->u().to_vector(), u1.to_vector());
  backward(d_real);
  std::vector<double> got = sn->weight().grad().value().to_vector();
  // Reference: the same loss with u, v put back and frozen.
  auto ref = sn_conv(12);
  Tensor u_buf = ref->u(), v_buf = ref->v();
  u_buf.copy_from(u1);
  v_buf.copy_from(v1);
  ref->eval();
  backward(sum(square(ref->forward(real))));
  std::vector<double> want = ref->weight().grad().value().to_vector();
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12);
  (void)d_fake;
}

// --- WGAN-GP through the spectral-normalised critic ---------------------------------------

constexpr std::int64_t B = 2, T = 8, C = 3, H = 4;

// D(u) = Linear(LeakyReLU(SN(Conv1D stride 2)(u))) with the weights passed in:
// w = {conv weight [3, C, H], conv bias [H], linear weight [T/2·H, 1], linear bias [1]}.
Var critic(SpectralNorm& sn, const Var& u, const std::vector<Var>& w) {
  Var h = leaky_relu(sn.apply(u, w[0], w[1]), 0.2);  // [B, T/2, H]
  return matmul(reshape(h, {B, -1}), w[2]) + w[3];   // [B, 1]
}

// mean_b (‖∇_u D(u)_b‖ − 1)², the norm over each sample's frames and channels.
Var penalty(SpectralNorm& sn, const Tensor& u_value, const std::vector<Var>& w) {
  Var u(u_value, true);
  Var g = grad({sum(critic(sn, u, w))}, {u}, {}, {.create_graph = true})[0];
  Var norm = sqrt(sum(square(g), {1, 2}) + 1e-12);
  return mean(square(norm - 1.0));
}

std::vector<Tensor> critic_weights(std::uint64_t seed) {
  return {random_tensor({3, C, H}, seed), random_tensor({H}, seed + 1, -0.1, 0.1), random_tensor({T / 2 * H, 1}, seed + 2),
          random_tensor({1}, seed + 3, -0.1, 0.1)};
}

TEST(SpectralNorm, WganGpPenaltyGradientMatchesFiniteDifferences) {
  // u, v warmed up on the checked weight, then frozen (eval), so that every finite-difference
  // evaluation sees the same function (see layers/convolutional_op_cases.cpp).
  auto sn = sn_conv(20, C, H);
  std::vector<Tensor> w = critic_weights(21);
  {
    NoGradGuard no_grad;
    for (int i = 0; i < 30; ++i) sn->normalized(Var(w[0]));
  }
  sn->eval();
  Tensor u = random_tensor({B, T, C}, 22, -2.0, 2.0);
  GradcheckResult r = gradcheck([&](const std::vector<Var>& ws) { return penalty(*sn, u, ws); }, w);
  EXPECT_TRUE(r.pass) << r.detail;
  EXPECT_LT(r.max_abs_err, 1e-6);
}

TEST(SpectralNorm, WganGpPenaltyReachesTheCriticInTrainingMode) {
  // The module's own parameters, training mode (a power iteration per critic call).
  Generator g(30);
  auto sn = std::make_shared<SpectralNorm>(std::make_shared<Conv1D>(C, H, 3, g, Conv1DOptions{.stride = 2, .padding = 1, .dtype = f64}), g);
  Linear head(T / 2 * H, 1, g, {.dtype = f64});
  auto d = [&](const Var& x) { return head(reshape(leaky_relu(sn->forward(x), 0.2), {B, -1})); };
  Var u(random_tensor({B, T, C}, 31), true);
  const std::vector<double> u_before = sn->u().to_vector();
  Var gu = grad({sum(d(u))}, {u}, {}, {.create_graph = true})[0];
  Var loss = mean(square(sqrt(sum(square(gu), {1, 2}) + 1e-12) - 1.0));
  backward(loss);
  EXPECT_NE(sn->u().to_vector(), u_before);
  // ∇_u D depends on the weights only (LeakyReLU's slopes are piecewise constant, biases
  // drop out of a gradient wrt the input), so those are what the penalty must move.
  for (Var p : {sn->weight(), head.weight()}) {
    ASSERT_TRUE(p.grad().defined());
    double norm = 0;
    for (double v : p.grad().value().to_vector()) {
      EXPECT_TRUE(std::isfinite(v));
      norm += v * v;
    }
    EXPECT_GT(norm, 0.0);
  }
}

TEST(SpectralNorm, ErrorsNameTheShapes) {
  auto sn = sn_conv(40);
  EXPECT_NE(error_of([&] { sn->apply(Var(random_tensor({1, 8, 3}, 1)), Var(random_tensor({3, 3, 5}, 2)), Var()); })
                .find("expected a weight [3, 3, 4], got [3, 3, 5]"),
            std::string::npos);
  EXPECT_NE(error_of([] { SpectralNorm(std::shared_ptr<Conv1D>(), default_generator()); }).find("null"), std::string::npos);
  Generator g(41);
  SpectralNorm lin(std::make_shared<Linear>(3, 2, g), g);
  EXPECT_NE(error_of([&] { lin(Var(Tensor::zeros({2, 4}))); }).find("[..., 3]"), std::string::npos);
}

}  // namespace
}  // namespace mograd
