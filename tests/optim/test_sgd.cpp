// SGD against values worked out by hand.
#include <gtest/gtest.h>

#include "optim/sgd.h"
#include "tests/optim/optim_test_util.h"

namespace mograd {
namespace {

using test::param;
using test::set_grad;

// w0 = 1, a constant gradient of 1, lr 0.1; the expected w after steps 1, 2, 3.
void expect_trajectory(SGDOptions o, const double (&expected)[3], Dtype dtype = Dtype::f64, double tol = 1e-14) {
  Var w = param({1.0}, {1}, dtype);
  SGD sgd({{"w", w}}, o);
  for (int t = 0; t < 3; ++t) {
    set_grad(w, {1.0});
    sgd.step();
    EXPECT_NEAR(w.item(), expected[t], tol) << "step " << t + 1;
  }
}

TEST(SGD, PlainStep) {
  // w ← w − lr·g
  expect_trajectory({.lr = 0.1}, {0.9, 0.8, 0.7});
}

TEST(SGD, Momentum) {
  // buf1 = g = 1                 w1 = 1 − 0.1·1     = 0.9
  // buf2 = 0.9·1 + 1 = 1.9       w2 = 0.9 − 0.19    = 0.71
  // buf3 = 0.9·1.9 + 1 = 2.71    w3 = 0.71 − 0.271  = 0.439
  expect_trajectory({.lr = 0.1, .momentum = 0.9}, {0.9, 0.71, 0.439});
}

TEST(SGD, NesterovMomentum) {
  // d = g + 0.9·buf:  buf1 = 1,    d1 = 1.9,   w1 = 0.81
  //                   buf2 = 1.9,  d2 = 2.71,  w2 = 0.539
  //                   buf3 = 2.71, d3 = 3.439, w3 = 0.1951
  expect_trajectory({.lr = 0.1, .momentum = 0.9, .nesterov = true}, {0.81, 0.539, 0.1951});
}

TEST(SGD, DampeningSkipsTheFirstStepAsInPyTorch) {
  // buf1 = g = 1 (no dampening on the first step), buf2 = 0.9 + 0.5 = 1.4, buf3 = 1.26 + 0.5 = 1.76
  expect_trajectory({.lr = 0.1, .momentum = 0.9, .dampening = 0.5}, {0.9, 0.76, 0.584});
}

TEST(SGD, WeightDecayIsAddedToTheGradient) {
  // d1 = 1 + 0.1·1 = 1.1 → w1 = 0.89;  d2 = 1 + 0.089 = 1.089 → w2 = 0.7811;
  // d3 = 1 + 0.07811 = 1.07811 → w3 = 0.673289
  expect_trajectory({.lr = 0.1, .weight_decay = 0.1}, {0.89, 0.7811, 0.673289});
}

TEST(SGD, MomentumWithWeightDecay) {
  // d1 = 1.1, buf1 = 1.1, w1 = 0.89;  d2 = 1.089, buf2 = 0.99 + 1.089 = 2.079, w2 = 0.6821;
  // d3 = 1.06821, buf3 = 1.8711 + 1.06821 = 2.93931, w3 = 0.388169
  expect_trajectory({.lr = 0.1, .momentum = 0.9, .weight_decay = 0.1}, {0.89, 0.6821, 0.388169});
}

TEST(SGD, Float32) { expect_trajectory({.lr = 0.1, .momentum = 0.9}, {0.9, 0.71, 0.439}, Dtype::f32, 1e-6); }

TEST(SGD, StateHoldsTheMomentumBufferOnlyWithMomentum) {
  Var w = param({1.0, 2.0}, {2});
  SGD plain({{"w", w}}, {.lr = 0.1});
  SGD heavy({{"w", w}}, {.lr = 0.1, .momentum = 0.5});
  std::vector<std::string> names, heavy_names;
  for (const auto& [k, v] : plain.state_dict()) names.push_back(k);
  for (const auto& [k, v] : heavy.state_dict()) heavy_names.push_back(k);
  EXPECT_EQ(names, (std::vector<std::string>{"sgd.lr", "sgd.step.w", "sgd.steps"}));
  EXPECT_EQ(heavy_names, (std::vector<std::string>{"sgd.lr", "sgd.momentum_buffer.w", "sgd.step.w", "sgd.steps"}));
  set_grad(w, {2.0, -4.0});
  heavy.step();
  EXPECT_EQ(heavy.state_dict().at("sgd.momentum_buffer.w").to_vector(), (std::vector<double>{2.0, -4.0}));
}

TEST(SGD, RejectsInvalidOptions) {
  Var w = param({1.0}, {1});
  test::expect_error([&] { SGD({{"w", w}}, {.nesterov = true}); }, {"[sgd]", "nesterov"});
  test::expect_error([&] { SGD({{"w", w}}, {.momentum = 0.9, .dampening = 0.1, .nesterov = true}); }, {"dampening"});
  test::expect_error([&] { SGD({{"w", w}}, {.momentum = -0.9}); }, {"momentum"});
  test::expect_error([&] { SGD({{"w", w}}, {.weight_decay = -1}); }, {"weight_decay"});
}

}  // namespace
}  // namespace mograd
