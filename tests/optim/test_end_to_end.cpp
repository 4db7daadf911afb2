// The optimizers minimise something real: a least-squares fit through autograd.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <functional>
#include <memory>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "optim/adam.h"
#include "optim/regularization.h"
#include "optim/sgd.h"
#include "tensor/random.h"

namespace mograd {
namespace {

// y = X·w* + b* + noise, X [64, 3]; the model y ≈ X·w + b.
struct LeastSquares {
  Tensor x, y;
  double baseline;  // "predict the mean": the loss of the best constant model, Var(y)
  double optimum;   // the least-squares optimum, from the normal equations

  explicit LeastSquares(Dtype dtype) {
    Generator gen(2021);
    const std::int64_t n = 64;
    Tensor xs = rand_normal({n, 3}, 0.0, 1.0, gen, Dtype::f64);
    const double w_true[3] = {1.5, -2.0, 0.5}, b_true = 0.3;
    std::vector<double> ys(n);
    Eigen::MatrixXd a(n, 4);
    Eigen::VectorXd yv(n);
    for (std::int64_t i = 0; i < n; ++i) {
      double v = b_true + 0.05 * gen.normal();
      for (int j = 0; j < 3; ++j) v += xs.at({i, j}) * w_true[j];
      ys[i] = v;
    }
    x = xs.to(dtype);
    y = Tensor::from(ys, {n, 1}, dtype);
    // The optimum of the data as the model sees it (rounded to float32 in the float32 run).
    for (std::int64_t i = 0; i < n; ++i) {
      for (int j = 0; j < 3; ++j) a(i, j) = x.at({i, j});
      a(i, 3) = 1.0;
      yv(i) = y.at({i, 0});
    }
    const Eigen::VectorXd coef = a.colPivHouseholderQr().solve(yv);
    optimum = (a * coef - yv).squaredNorm() / n;
    baseline = (yv.array() - yv.mean()).square().mean();
  }

  Var loss(const Var& w, const Var& b) const { return mean(square(matmul(Var(x), w) + b - Var(y))); }
};

using Factory = std::function<std::unique_ptr<Optimizer>(NamedParameters)>;

double fit(const LeastSquares& problem, Dtype dtype, const Factory& make, int epochs) {
  Var w(Tensor::zeros({3, 1}, dtype), true), b(Tensor::zeros({1}, dtype), true);
  std::unique_ptr<Optimizer> opt = make({{"w", w}, {"b", b}});
  for (int epoch = 0; epoch < epochs; ++epoch) {
    opt->zero_grad();
    backward(problem.loss(w, b));
    clip_grad_norm(opt->parameters(), 100.0);
    opt->step();
  }
  NoGradGuard no_grad;
  return problem.loss(w, b).item();
}

TEST(EndToEnd, AdamFitsLeastSquaresFarBelowThePredictTheMeanBaseline) {
  for (Dtype dtype : {Dtype::f64, Dtype::f32}) {
    SCOPED_TRACE(dtype_name(dtype));
    LeastSquares problem(dtype);
    ASSERT_GT(problem.baseline, 1.0);    // Var(y) ≈ 1.5² + 2² + 0.5² = 6.5
    ASSERT_LT(problem.optimum, 0.005);   // the noise, 0.05²
    const double final_loss = fit(problem, dtype, [](NamedParameters p) {
      return std::make_unique<Adam>(std::move(p), AdamOptions{.lr = 0.05});
    }, 1000);
    EXPECT_LT(final_loss, 1e-3 * problem.baseline);
    // At the least-squares optimum, to float32's or float64's precision.
    const double tolerance = dtype == Dtype::f64 ? 1e-8 : 1e-5;
    EXPECT_LT(final_loss, problem.optimum * (1 + tolerance)) << "optimum " << problem.optimum;
  }
}

TEST(EndToEnd, AdamWAndSgdMomentumFitItToo) {
  LeastSquares problem(Dtype::f64);
  const double adamw = fit(problem, Dtype::f64, [](NamedParameters p) {
    return std::make_unique<AdamW>(std::move(p), AdamWOptions{.lr = 0.05, .weight_decay = 1e-4});
  }, 1500);
  const double sgd = fit(problem, Dtype::f64, [](NamedParameters p) {
    return std::make_unique<SGD>(std::move(p), SGDOptions{.lr = 0.05, .momentum = 0.9});
  }, 1000);
  EXPECT_LT(adamw, problem.optimum * (1 + 1e-3));  // the decay pulls slightly off the optimum
  EXPECT_LT(sgd, problem.optimum * (1 + 1e-8));
}

}  // namespace
}  // namespace mograd
