// The smoothing baselines against their definitions.
#include <gtest/gtest.h>

#include <cmath>

#include "train/eval/smoothing.h"

namespace mograd {
namespace {

TEST(Smoothing, ExponentialFollowsItsRecurrence) {
  Tensor x = Tensor::from({0, 10, 1, 20, 2, 30}, {3, 2}, Dtype::f64);
  Tensor y = exponential_smoothing(x, 0.3);
  EXPECT_DOUBLE_EQ(y.at({0, 0}), 0.0);
  EXPECT_DOUBLE_EQ(y.at({1, 0}), 0.3 * 1.0);
  EXPECT_DOUBLE_EQ(y.at({2, 0}), 0.3 * 2.0 + 0.7 * 0.3);
  EXPECT_DOUBLE_EQ(y.at({2, 1}), 0.3 * 30.0 + 0.7 * (0.3 * 20.0 + 0.7 * 10.0));
  EXPECT_EQ(exponential_smoothing(x, 1.0).to_vector(), x.to_vector());
}

TEST(Smoothing, GaussianKeepsConstantsAndLinesAndRenormalisesAtTheEnds) {
  Tensor c = Tensor::full({20, 1}, 0.4, Dtype::f64);
  for (double v : gaussian_smoothing(c, 2.0).to_vector()) EXPECT_NEAR(v, 0.4, 1e-15);
  std::vector<double> ramp;
  for (int t = 0; t < 40; ++t) ramp.push_back(t);
  Tensor r = Tensor::from(ramp, {40, 1}, Dtype::f64);
  Tensor s = gaussian_smoothing(r, 1.0);
  EXPECT_NEAR(s.at({20, 0}), 20.0, 1e-12);  // symmetric window: a line is unchanged inside
  EXPECT_GT(s.at({0, 0}), 0.0);             // the truncated window at the start leans inward
}

TEST(Smoothing, GaussianAttenuatesASpike) {
  Tensor x = Tensor::zeros({21, 1}, Dtype::f64);
  x.data<double>()[10] = 1.0;
  Tensor y = gaussian_smoothing(x, 1.0);
  double norm = 0;
  for (int k = -3; k <= 3; ++k) norm += std::exp(-0.5 * k * k);
  EXPECT_NEAR(y.at({10, 0}), 1.0 / norm, 1e-12);
  EXPECT_NEAR(mean_squared_error(x, Tensor::zeros({21, 1}, Dtype::f64)), 1.0 / 21.0, 1e-15);
}

}  // namespace
}  // namespace mograd
