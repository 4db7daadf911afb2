// Adam and AdamW against their closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "optim/adam.h"
#include "tensor/ops_elementwise.h"
#include "tests/optim/optim_test_util.h"

namespace mograd {
namespace {

using test::bit_equal;
using test::param;
using test::set_grad;

// f(w) = ½ Σ a_i (w_i − c_i)², so ∇f = a ⊙ (w − c).
constexpr double kA[2] = {1.0, 4.0};
constexpr double kC[2] = {0.5, -1.0};
constexpr double kW0[2] = {2.0, 1.0};

Var quadratic(const Var& w) {
  Var a(Tensor::from({kA[0], kA[1]}, {2}, w.dtype()));
  Var c(Tensor::from({kC[0], kC[1]}, {2}, w.dtype()));
  return 0.5 * sum(a * square(w - c));
}

struct Hyper {
  double lr, beta1, beta2, eps, weight_decay;
};

// Three Adam steps on the quadratic, by hand: m, v, bias correction, eps outside the root.
void check_first_three_steps(const Hyper& h, Dtype dtype, double tolerance) {
  Var w = param({kW0[0], kW0[1]}, {2}, dtype);
  Adam adam({{"w", w}}, {.lr = h.lr, .beta1 = h.beta1, .beta2 = h.beta2, .eps = h.eps, .weight_decay = h.weight_decay});

  double x[2] = {kW0[0], kW0[1]}, m[2] = {0, 0}, v[2] = {0, 0};
  for (int t = 1; t <= 3; ++t) {
    adam.zero_grad();
    backward(quadratic(w));
    adam.step();
    for (int i = 0; i < 2; ++i) {
      const double g = kA[i] * (x[i] - kC[i]) + h.weight_decay * x[i];  // L2 coupled into the gradient
      m[i] = h.beta1 * m[i] + (1 - h.beta1) * g;
      v[i] = h.beta2 * v[i] + (1 - h.beta2) * g * g;
      const double m_hat = m[i] / (1 - std::pow(h.beta1, t));
      const double v_hat = v[i] / (1 - std::pow(h.beta2, t));
      x[i] -= h.lr * m_hat / (std::sqrt(v_hat) + h.eps);
      if (t == 1) {
        // After one step m̂ = g and v̂ = g²: the step is lr · g / (|g| + eps).
        EXPECT_NEAR(m_hat, g, 1e-15 * std::abs(g));
        EXPECT_NEAR(v_hat, g * g, 1e-15 * g * g);
      }
    }
    const StateDict s = adam.state_dict();
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(w.value().at({i}), x[i], tolerance) << "step " << t << " element " << i;
      EXPECT_NEAR(s.at("adam.exp_avg.w").at({i}), m[i], tolerance) << "step " << t;
      EXPECT_NEAR(s.at("adam.exp_avg_sq.w").at({i}), v[i], tolerance) << "step " << t;
    }
    EXPECT_EQ(s.at("adam.step.w").item(), t);
    EXPECT_EQ(adam.parameter_steps("w"), t);
  }
  EXPECT_EQ(adam.steps(), 3);
}

TEST(Adam, FirstThreeStepsMatchTheClosedFormFloat64) {
  check_first_three_steps({.lr = 0.1, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8, .weight_decay = 0}, Dtype::f64, 1e-12);
}

TEST(Adam, EpsIsOutsideTheSquareRoot) {
  // eps 0.5 against |g| of 1.5 and 12: inside the root it would change every step visibly.
  check_first_three_steps({.lr = 0.1, .beta1 = 0.8, .beta2 = 0.99, .eps = 0.5, .weight_decay = 0}, Dtype::f64, 1e-12);
}

TEST(Adam, WeightDecayIsL2AddedToTheGradient) {
  check_first_three_steps({.lr = 0.05, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8, .weight_decay = 0.3}, Dtype::f64, 1e-12);
}

TEST(Adam, Float32FollowsTheSameFormula) {
  check_first_three_steps({.lr = 0.1, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8, .weight_decay = 0.1}, Dtype::f32, 2e-6);
}

TEST(Adam, StepSizeIsAboutLrOnTheFirstStep) {
  Var w = param({1.0, -2.0, 3.0}, {3});
  set_grad(w, {1e-3, -50.0, 7.0});
  Adam adam({{"w", w}}, {.lr = 0.01});
  adam.step();
  EXPECT_NEAR(w.value().at({0}), 1.0 - 0.01, 1e-7);
  EXPECT_NEAR(w.value().at({1}), -2.0 + 0.01, 1e-9);
  EXPECT_NEAR(w.value().at({2}), 3.0 - 0.01, 1e-9);
}

TEST(Adam, RejectsInvalidHyperparameters) {
  Var w = param({1.0}, {1});
  test::expect_error([&] { Adam({{"w", w}}, {.beta1 = 1.0}); }, {"[adam]", "beta1"});
  test::expect_error([&] { Adam({{"w", w}}, {.beta2 = -0.1}); }, {"beta2"});
  test::expect_error([&] { Adam({{"w", w}}, {.lr = -1.0}); }, {"learning rate"});
  test::expect_error([&] { AdamW({{"w", w}}, {.eps = -1.0}); }, {"[adamw]", "eps"});
  test::expect_error([&] { Adam({{"w", w}, {"w", param({2.0}, {1})}}); }, {"two parameters are named 'w'"});
  test::expect_error([&] { Adam({{"a", w}, {"b", w}}); }, {"'a' and 'b' are the same parameter"});
  Var q = w * 2.0;
  test::expect_error([&] { Adam({{"q", q}}); }, {"'q'", "only leaves"});
}

TEST(Adam, RejectsAGradientOfTheWrongShapeBeforeTouchingAnything) {
  Var a = param({1.0, 2.0}, {2}), b = param({3.0}, {1});
  set_grad(a, {1.0, 1.0});
  test::force_malformed_grad(b, Tensor::from({1.0, 1.0}, {2}, Dtype::f64));
  Adam adam({{"a", a}, {"b", b}});
  test::expect_error([&] { adam.step(); }, {"'b'", "[2]", "[1]"});
  EXPECT_EQ(a.value().to_vector(), (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(adam.steps(), 0);
}

// --- AdamW ---------------------------------------------------------------------------------

TEST(AdamW, WithZeroGradientsOnlyTheDecoupledDecayActs) {
  const double lr = 0.1, wd = 0.5;
  for (Dtype dtype : {Dtype::f32, Dtype::f64}) {
    Var p = param({1.0, -3.0, 0.25}, {3}, dtype), q = param({1.0, -3.0, 0.25}, {3}, dtype);
    AdamW adamw({{"p", p}}, {.lr = lr, .weight_decay = wd});
    Adam adam({{"q", q}}, {.lr = lr});
    Tensor expected = p.value().clone();
    for (int t = 0; t < 4; ++t) {
      set_grad(p, {0.0, 0.0, 0.0});
      set_grad(q, {0.0, 0.0, 0.0});
      adamw.step();
      adam.step();
      // p ← p · (1 − lr·wd), in the parameter's dtype; m = v = 0 so the Adam part is 0.
      dispatch(dtype, [&](auto tag) {
        using T = decltype(tag);
        T* e = expected.data<T>();
        for (int i = 0; i < 3; ++i) e[i] *= T(1 - lr * wd);
      });
      EXPECT_TRUE(bit_equal(p.value(), expected)) << dtype_name(dtype) << " step " << t;
      EXPECT_EQ(q.value().to_vector(), (std::vector<double>{1.0, -3.0, 0.25}));
    }
  }
}

TEST(AdamW, DiffersFromAdamExactlyByTheDecoupledDecay) {
  const double lr = 0.05, wd = 0.2;
  const std::vector<std::vector<double>> grads = {{1.0, -2.0}, {0.5, 0.5}, {-1.5, 3.0}, {2.0, -0.25}, {0.1, 1.0}};
  Var p = param({1.0, -1.0}, {2}), q = param({1.0, -1.0}, {2}), r = param({1.0, -1.0}, {2});
  AdamW adamw({{"w", p}}, {.lr = lr, .weight_decay = wd});
  Adam adam({{"w", q}}, {.lr = lr});
  Adam coupled({{"w", r}}, {.lr = lr, .weight_decay = wd});
  std::vector<double> expected = p.value().to_vector();
  for (const auto& g : grads) {
    // The gradients do not depend on the parameters, so m and v are the same in both.
    for (const Var* v : {&p, &q, &r}) set_grad(*v, Tensor::from(g, {2}, Dtype::f64));
    std::vector<double> before = q.value().to_vector();
    adamw.step();
    adam.step();
    coupled.step();
    std::vector<double> after = q.value().to_vector();
    for (int i = 0; i < 2; ++i) {
      expected[i] = expected[i] * (1 - lr * wd) - (before[i] - after[i]);  // decay, then Adam's own update
      EXPECT_NEAR(p.value().at({i}), expected[i], 1e-15);
    }
    EXPECT_TRUE(bit_equal(adamw.state_dict().at("adamw.exp_avg.w"), adam.state_dict().at("adam.exp_avg.w")));
    EXPECT_TRUE(bit_equal(adamw.state_dict().at("adamw.exp_avg_sq.w"), adam.state_dict().at("adam.exp_avg_sq.w")));
  }
  // Adam's L2 goes through the moments instead.
  EXPECT_FALSE(bit_equal(coupled.state_dict().at("adam.exp_avg.w"), adam.state_dict().at("adam.exp_avg.w")));
  EXPECT_GT(std::abs(r.value().at({0}) - p.value().at({0})), 1e-6);
}

TEST(AdamW, WithoutWeightDecayIsAdamBitForBit) {
  Var p = param({0.3, -0.7, 2.0}, {3}, Dtype::f32), q = param({0.3, -0.7, 2.0}, {3}, Dtype::f32);
  AdamW adamw({{"w", p}}, {.lr = 0.01, .weight_decay = 0.0});
  Adam adam({{"w", q}}, {.lr = 0.01});
  for (int t = 0; t < 5; ++t) {
    for (const Var* v : {&p, &q}) {
      NoGradGuard g;
      set_grad(*v, mul_scalar(v->value(), 3.0).to(Dtype::f32));
    }
    adamw.step();
    adam.step();
    EXPECT_TRUE(bit_equal(p.value(), q.value()));
  }
  EXPECT_EQ(adamw.kind(), "adamw");
  EXPECT_TRUE(adamw.decoupled_weight_decay());
  EXPECT_FALSE(adam.decoupled_weight_decay());
}

}  // namespace
}  // namespace mograd
