// BatchNorm1D against statistics computed by hand: training output, running statistics
// with momentum (unbiased variance), eval on the running statistics, freezing, no update in
// eval, and the in-place buffers.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/batch_norm.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"
#include "tensor/random.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

constexpr Dtype f64 = Dtype::f64;
constexpr std::int64_t B = 3, T = 5, C = 4;

struct Stats {
  std::vector<double> mean, biased_var, unbiased_var;
};

// Per channel, over every (b, t).
Stats stats_of(const Tensor& x) {
  const std::int64_t c_ = x.shape()[x.rank() - 1], n = x.numel() / c_;
  std::vector<double> v = x.to_vector();
  Stats s{std::vector<double>(c_, 0.0), std::vector<double>(c_, 0.0), std::vector<double>(c_, 0.0)};
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t c = 0; c < c_; ++c) s.mean[c] += v[i * c_ + c] / static_cast<double>(n);
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t c = 0; c < c_; ++c) {
      double d = v[i * c_ + c] - s.mean[c];
      s.biased_var[c] += d * d / static_cast<double>(n);
      s.unbiased_var[c] += d * d / static_cast<double>(n - 1);
    }
  return s;
}

// (x − mean) / √(var + eps) · w + b, channels last.
std::vector<double> normalised(const Tensor& x, const std::vector<double>& mean, const std::vector<double>& var,
                               const std::vector<double>& w, const std::vector<double>& b, double eps = 1e-5) {
  const std::int64_t c_ = x.shape()[x.rank() - 1];
  std::vector<double> v = x.to_vector(), y(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::size_t c = i % static_cast<std::size_t>(c_);
    y[i] = (v[i] - mean[c]) / std::sqrt(var[c] + eps) * w[c] + b[c];
  }
  return y;
}

void expect_close(const std::vector<double>& got, const std::vector<double>& want, double tol, const char* what = "") {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], tol) << what << " at " << i;
}

// A module with non-trivial affine parameters.
std::unique_ptr<BatchNorm1D> make_bn() {
  auto bn = std::make_unique<BatchNorm1D>(C, BatchNormOptions{.dtype = f64});
  Tensor w = bn->weight()->value(), b = bn->bias()->value();
  w.copy_from(Tensor::from({0.5, 1.0, 2.0, -1.0}, {C}, f64));
  b.copy_from(Tensor::from({0.1, -0.2, 0.0, 3.0}, {C}, f64));
  return bn;
}

TEST(BatchNorm1D, ParametersAndBuffers) {
  BatchNorm1D bn(C);
  std::vector<std::string> params, buffers;
  for (auto& [n, p] : bn.named_parameters()) params.push_back(n);
  for (auto& [n, t] : bn.named_buffers()) buffers.push_back(n);
  EXPECT_EQ(params, (std::vector<std::string>{"weight", "bias"}));
  EXPECT_EQ(buffers, (std::vector<std::string>{"running_mean", "running_var", "num_batches_tracked"}));
  EXPECT_EQ(bn.weight()->value().to_vector(), std::vector<double>(C, 1.0));
  EXPECT_EQ(bn.bias()->value().to_vector(), std::vector<double>(C, 0.0));
  EXPECT_EQ(bn.running_mean().to_vector(), std::vector<double>(C, 0.0));
  EXPECT_EQ(bn.running_var().to_vector(), std::vector<double>(C, 1.0));
  EXPECT_EQ(bn.num_batches_tracked(), 0.0);
  EXPECT_EQ(bn.describe(), "BatchNorm1D(4)");
  BatchNorm1D plain(C, {.affine = false, .track_running_stats = false});
  EXPECT_EQ(plain.parameter_count(), 0);
  EXPECT_TRUE(plain.named_buffers().empty());
}

TEST(BatchNorm1D, TrainingNormalisesWithTheBiasedBatchVariance) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  Tensor x = random_tensor({B, T, C}, 1, -2.0, 3.0);
  Stats s = stats_of(x);
  Var y = bn(Var(x));
  EXPECT_EQ(y.shape(), x.shape());
  expect_close(y.value().to_vector(),
               normalised(x, s.mean, s.biased_var, bn.weight()->value().to_vector(), bn.bias()->value().to_vector()), 1e-12);
  // Without the affine part every channel has mean 0 and (biased) variance var/(var + eps).
  BatchNorm1D raw(C, {.affine = false, .dtype = f64});
  Stats out = stats_of(raw(Var(x)).value());
  for (std::int64_t c = 0; c < C; ++c) {
    EXPECT_NEAR(out.mean[c], 0.0, 1e-12);
    EXPECT_NEAR(out.biased_var[c], s.biased_var[c] / (s.biased_var[c] + 1e-5), 1e-12);
  }
}

TEST(BatchNorm1D, RunningStatisticsFollowTheMomentumWithTheUnbiasedVariance) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  std::vector<double> rm(C, 0.0), rv(C, 1.0);
  const double m = 0.1;
  for (int step = 0; step < 4; ++step) {
    Tensor x = random_tensor({B, T, C}, 10 + step, -1.0 + step, 2.0 + 2 * step);
    Stats s = stats_of(x);
    bn(Var(x));
    for (std::int64_t c = 0; c < C; ++c) {
      rm[c] = (1 - m) * rm[c] + m * s.mean[c];
      rv[c] = (1 - m) * rv[c] + m * s.unbiased_var[c];
    }
    expect_close(bn.running_mean().to_vector(), rm, 1e-12, "running_mean");
    expect_close(bn.running_var().to_vector(), rv, 1e-12, "running_var");
    EXPECT_EQ(bn.num_batches_tracked(), step + 1.0);
  }
}

TEST(BatchNorm1D, UnsetMomentumIsACumulativeAverage) {
  BatchNorm1D bn(C, {.momentum = std::nullopt, .dtype = f64});
  std::vector<double> mean_sum(C, 0.0), var_sum(C, 0.0);
  const int steps = 5;
  for (int step = 0; step < steps; ++step) {
    Tensor x = random_tensor({B, T, C}, 20 + step, -3.0, 1.0 + step);
    Stats s = stats_of(x);
    for (std::int64_t c = 0; c < C; ++c) {
      mean_sum[c] += s.mean[c];
      var_sum[c] += s.unbiased_var[c];
    }
    bn(Var(x));
  }
  for (std::int64_t c = 0; c < C; ++c) {
    EXPECT_NEAR(bn.running_mean().to_vector()[c], mean_sum[c] / steps, 1e-12);
    EXPECT_NEAR(bn.running_var().to_vector()[c], var_sum[c] / steps, 1e-12);
  }
}

TEST(BatchNorm1D, EvalUsesTheRunningStatisticsAndUpdatesNothing) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  for (int step = 0; step < 3; ++step) bn(Var(random_tensor({B, T, C}, 30 + step, 0.0, 4.0)));
  bn.eval();
  const std::vector<double> rm = bn.running_mean().to_vector(), rv = bn.running_var().to_vector();
  Tensor x = random_tensor({2, 7, C}, 40, -1.0, 5.0);
  Var y = bn(Var(x));
  expect_close(y.value().to_vector(), normalised(x, rm, rv, bn.weight()->value().to_vector(), bn.bias()->value().to_vector()), 1e-12);
  EXPECT_EQ(bn.running_mean().to_vector(), rm);
  EXPECT_EQ(bn.running_var().to_vector(), rv);
  EXPECT_EQ(bn.num_batches_tracked(), 3.0);
  // Each sample on its own: eval is per-sample, batch statistics are not used.
  Var one = bn(Var(x.narrow_rows(1, 2)));
  const std::vector<double> all = y.value().to_vector();
  expect_close(one.value().to_vector(), std::vector<double>(all.begin() + 7 * C, all.end()), 1e-12);
  // A single frame is fine in eval, not in training.
  EXPECT_NO_THROW(bn(Var(random_tensor({1, 1, C}, 41))));
  bn.train();
  EXPECT_NE(error_of([&] { bn(Var(random_tensor({1, 1, C}, 41))); }).find("more than one value per channel"), std::string::npos);
  EXPECT_EQ(bn.num_batches_tracked(), 3.0);
}

TEST(BatchNorm1D, AFrozenModuleStillTracksStatisticsInTraining) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  bn.requires_grad(false);
  Tensor x = random_tensor({B, T, C}, 50, 1.0, 3.0);
  Stats s = stats_of(x);
  Var xv(x, true);
  Var y = bn(xv);
  for (std::int64_t c = 0; c < C; ++c) {
    EXPECT_NEAR(bn.running_mean().to_vector()[c], 0.1 * s.mean[c], 1e-12);
    EXPECT_NEAR(bn.running_var().to_vector()[c], 0.9 + 0.1 * s.unbiased_var[c], 1e-12);
  }
  EXPECT_EQ(bn.num_batches_tracked(), 1.0);
  // The gradient still flows to the input, not to the frozen parameters.
  backward(sum(square(y)));
  EXPECT_TRUE(xv.grad().defined());
  EXPECT_FALSE(bn.weight()->grad().defined());
  EXPECT_FALSE(bn.bias()->grad().defined());
  // Under no-grad too (evaluation passes of a model kept in training mode).
  {
    NoGradGuard no_grad;
    bn(Var(x));
  }
  EXPECT_EQ(bn.num_batches_tracked(), 2.0);
}

TEST(BatchNorm1D, BuffersAreUpdatedInPlace) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  StateDict before = bn.state_dict();  // shares storage with the module
  bn(Var(random_tensor({B, T, C}, 60, 2.0, 3.0)));
  EXPECT_EQ(before.at("running_mean").to_vector(), bn.running_mean().to_vector());
  EXPECT_EQ(before.at("num_batches_tracked").item(), 1.0);
  EXPECT_GT(before.at("running_mean").to_vector()[0], 0.1);
}

TEST(BatchNorm1D, AnEvalGraphIsNotChangedByALaterUpdate) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  bn(Var(random_tensor({B, T, C}, 70)));
  bn.eval();
  const std::vector<double> rm = bn.running_mean().to_vector(), rv = bn.running_var().to_vector();
  Tensor x = random_tensor({B, T, C}, 71);
  Var y = bn(Var(x));
  bn.train();
  bn(Var(random_tensor({B, T, C}, 72, 5.0, 9.0)));  // rewrites the running statistics in place
  backward(sum(y));
  // dΣy/dw_c = Σ (x − rm_c) / √(rv_c + eps), with the statistics y was computed with.
  std::vector<double> xs = x.to_vector(), want(C, 0.0);
  for (std::size_t i = 0; i < xs.size(); ++i) want[i % C] += (xs[i] - rm[i % C]) / std::sqrt(rv[i % C] + 1e-5);
  expect_close(bn.weight()->grad().value().to_vector(), want, 1e-12, "weight grad");
  for (double g : bn.bias()->grad().value().to_vector()) EXPECT_DOUBLE_EQ(g, B * T);
}

// The fused training node against the same computation in plain Var ops: values, first-order
// gradients (the fused backward kernel) and second-order ones (the recorded backward).
TEST(BatchNorm1D, TheFusedNodeMatchesTheVarOpReference) {
  Tensor x = random_tensor({B, T, C}, 90, -2.0, 3.0), w = random_tensor({C}, 91, 0.5, 1.5), b = random_tensor({C}, 92);
  Tensor r = random_tensor({B, T, C}, 93), r2 = random_tensor({B, T, C}, 94);
  auto run = [&](bool fused) {
    Var xv(x, true), wv(w, true), bv(b, true);
    Var y = fused ? batch_norm(xv, Tensor(), Tensor(), wv, bv, true, 0.1, 1e-5) : batch_norm_reference(xv, wv, bv, 1e-5);
    std::vector<Var> first = grad({y}, {xv, wv, bv}, {Var(r)}, {.retain_graph = true});
    std::vector<Var> with_graph = grad({y}, {xv, wv, bv}, {Var(r)}, {.create_graph = true});
    std::vector<Var> second = grad({sum(with_graph[0] * Var(r2)) + sum(square(with_graph[1]))}, {xv, wv});
    std::vector<std::vector<double>> out{y.value().to_vector()};
    for (const Var& g : first) out.push_back(g.value().to_vector());
    for (const Var& g : second) out.push_back(g.value().to_vector());
    return out;
  };
  auto fused = run(true), reference = run(false);
  const char* what[] = {"y", "dx", "dw", "db", "d2x", "d2w"};
  for (std::size_t i = 0; i < fused.size(); ++i) expect_close(fused[i], reference[i], 1e-11, what[i]);
  // float32: the fused node accumulates in double, so it is at least as close to the truth.
  Var x32(x.to(Dtype::f32), true);
  Var y32 = batch_norm(x32, Tensor(), Tensor(), Var(w.to(Dtype::f32)), Var(b.to(Dtype::f32)), true, 0.1, 1e-5);
  expect_close(y32.value().to_vector(), fused[0], 1e-5, "y float32");
  backward(y32, Var(r.to(Dtype::f32)));
  expect_close(x32.grad().value().to_vector(), fused[1], 1e-4, "dx float32");
}

// The mean and variance come from one pass of shifted sums: a channel whose mean is far
// above its spread must still normalise to the reference (|mean| / std ≈ 2·10⁴ in float64;
// in float32 ≈ 350, where y = x·scale + shift itself starts to lose digits).
TEST(BatchNorm1D, OnePassStatisticsHoldForALargeMean) {
  Tensor noise = random_tensor({B, T, C}, 97, -1.0, 1.0);
  auto check = [&](double spread, Dtype dtype, double tol) {
    Tensor x = add_scalar(mul_scalar(noise, spread), 100.0).to(dtype);
    std::vector<double> want = batch_norm_reference(Var(x.to(f64)), Var(), Var(), 1e-5).value().to_vector();
    expect_close(batch_norm(Var(x), Tensor(), Tensor(), Var(), Var(), true, 0.1, 1e-5).value().to_vector(), want, tol,
                 dtype == f64 ? "float64" : "float32");
  };
  check(1e-2, f64, 1e-9);
  check(0.5, Dtype::f32, 1e-4);
}

TEST(BatchNorm1D, TheFusedNodeGivesTheSameBitsAtAnyThreadCount) {
  Tensor x = random_tensor({16, 64, 48}, 95).to(Dtype::f32), r = random_tensor({16, 64, 48}, 96).to(Dtype::f32);
  auto run = [&](int threads) {
    const int saved = num_threads();
    set_num_threads(threads);
    BatchNorm1D bn(48);
    Var xv(x, true);
    Var y = bn(xv);
    backward(y, Var(r));
    std::vector<double> out = y.value().to_vector(), gx = xv.grad().value().to_vector(), gw = bn.weight()->grad().value().to_vector();
    out.insert(out.end(), gx.begin(), gx.end());
    out.insert(out.end(), gw.begin(), gw.end());
    std::vector<double> rm = bn.running_var().to_vector();
    out.insert(out.end(), rm.begin(), rm.end());
    set_num_threads(saved);
    return out;
  };
  EXPECT_EQ(run(1), run(2));
}

TEST(BatchNorm1D, RankTwoInputsAreRowsOfFeatures) {
  auto owned = make_bn();
  BatchNorm1D& bn = *owned;
  Tensor x = random_tensor({6, C}, 80);
  Stats s = stats_of(x);
  expect_close(bn(Var(x)).value().to_vector(),
               normalised(x, s.mean, s.biased_var, bn.weight()->value().to_vector(), bn.bias()->value().to_vector()), 1e-12);
}

TEST(BatchNorm1D, ErrorsNameTheShapes) {
  BatchNorm1D bn(C, {.dtype = f64});
  EXPECT_NE(error_of([&] { bn(Var(random_tensor({2, 3, 5}, 1))); }).find("expected input [B, T, 4] or [N, 4], got [2, 3, 5]"),
            std::string::npos);
  EXPECT_NE(error_of([&] { bn(Var(Tensor::zeros({2, 3, C}))); }).find("float32"), std::string::npos);
  EXPECT_NE(error_of([] { BatchNorm1D(0); }).find("positive"), std::string::npos);
}

}  // namespace
}  // namespace mograd
