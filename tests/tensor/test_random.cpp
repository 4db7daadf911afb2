#include "tensor/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "test_util.h"

namespace mograd {
namespace {

using test::throws_error;

constexpr std::int64_t kSamples = 100'000;

struct Moments {
  double mean, stddev, min, max;
};

Moments moments(const std::vector<double>& v) {
  double s = 0, lo = v[0], hi = v[0];
  for (double x : v) s += x, lo = std::min(lo, x), hi = std::max(hi, x);
  double mean = s / static_cast<double>(v.size()), ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return {mean, std::sqrt(ss / static_cast<double>(v.size() - 1)), lo, hi};
}

TEST(Random, SameSeedSameNumbers) {
  Generator a(42), b(42);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.next_u64(), b.next_u64()) << i;
  Generator c(7), d(7);
  EXPECT_EQ(rand_uniform(Shape{3, 50}, -1, 1, c).to_vector(), rand_uniform(Shape{3, 50}, -1, 1, d).to_vector());
  EXPECT_EQ(rand_normal(Shape{101}, 0, 1, c, Dtype::f64).to_vector(), rand_normal(Shape{101}, 0, 1, d, Dtype::f64).to_vector());
  EXPECT_EQ(rand_bernoulli(Shape{64}, 0.5, c).to_vector(), rand_bernoulli(Shape{64}, 0.5, d).to_vector());
}

TEST(Random, DifferentSeedsDiffer) {
  Generator a(1), b(2);
  std::vector<double> x = rand_uniform(Shape{1000}, 0, 1, a, Dtype::f64).to_vector();
  std::vector<double> y = rand_uniform(Shape{1000}, 0, 1, b, Dtype::f64).to_vector();
  int same = 0;
  for (std::size_t i = 0; i < x.size(); ++i) same += x[i] == y[i];
  EXPECT_LT(same, 5);
  // Consecutive draws from one generator differ too.
  Generator c(1);
  EXPECT_NE(c.next_u64(), c.next_u64());
}

TEST(Random, ReseedingReplays) {
  Generator g(5);
  std::vector<double> first = rand_normal(Shape{11}, 0, 1, g, Dtype::f64).to_vector();  // odd: leaves a spare
  g.seed(5);
  EXPECT_EQ(rand_normal(Shape{11}, 0, 1, g, Dtype::f64).to_vector(), first);
  // A fresh generator and a reseeded one agree, whatever the reseeded one did before.
  Generator h(5);
  EXPECT_EQ(rand_normal(Shape{11}, 0, 1, h, Dtype::f64).to_vector(), first);
}

TEST(Random, ManualSeedDrivesTheDefaultGenerator) {
  manual_seed(123);
  std::vector<double> a = rand_uniform(Shape{20}, 0, 1, default_generator()).to_vector();
  manual_seed(123);
  std::vector<double> b = rand_uniform(Shape{20}, 0, 1, default_generator()).to_vector();
  EXPECT_EQ(a, b);
  manual_seed(124);
  EXPECT_NE(rand_uniform(Shape{20}, 0, 1, default_generator()).to_vector(), a);
}

TEST(Random, UniformIsInRangeWithTheRightMoments) {
  Generator g(11);
  std::vector<double> v = rand_uniform(Shape{kSamples}, 0, 1, g, Dtype::f64).to_vector();
  Moments m = moments(v);
  EXPECT_GE(m.min, 0.0);
  EXPECT_LT(m.max, 1.0);
  EXPECT_NEAR(m.mean, 0.5, 0.005);                  // σ of the mean ≈ 0.0009
  EXPECT_NEAR(m.stddev, std::sqrt(1.0 / 12.0), 0.005);
  // Each tenth of [0, 1) gets about a tenth of the samples.
  std::vector<int> bins(10, 0);
  for (double x : v) ++bins[static_cast<std::size_t>(x * 10)];
  for (int c : bins) EXPECT_NEAR(c, kSamples / 10, 600);  // σ ≈ 95
}

TEST(Random, UniformWithBoundsAndFloat32) {
  Generator g(12);
  Tensor t = rand_uniform(Shape{kSamples}, -3.0, 5.0, g);
  EXPECT_EQ(t.dtype(), Dtype::f32);
  Moments m = moments(t.to_vector());
  EXPECT_GE(m.min, -3.0);
  EXPECT_LE(m.max, 5.0);
  EXPECT_LT(m.min, -2.9);
  EXPECT_GT(m.max, 4.9);
  EXPECT_NEAR(m.mean, 1.0, 0.04);  // σ of the mean ≈ 0.0073
  for (int i = 0; i < 1000; ++i) {
    double u = g.uniform(2.0, 2.5);
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 2.5);
  }
}

TEST(Random, Float32UniformStaysBelowHi) {
  // Seed 159's 30241st draw is within 2^-25 of 1: rounded to float32 it would be 1 itself.
  Generator g(159);
  std::vector<double> v = rand_uniform(Shape{1 << 15}, 0.0, 1.0, g).to_vector();
  for (std::size_t i = 0; i < v.size(); ++i) {
    ASSERT_GE(v[i], 0.0) << i;
    ASSERT_LT(v[i], 1.0) << i;
  }
  Generator h(159);
  std::vector<double> w = rand_uniform(Shape{1 << 15}, 0.0, 1.0, h, Dtype::f64).to_vector();
  EXPECT_GT(w[30240], 1.0 - 0x1.0p-25);  // the draw that rounds up
}

TEST(Random, NormalHasMeanZeroAndUnitStd) {
  Generator g(13);
  std::vector<double> v = rand_normal(Shape{kSamples}, 0, 1, g, Dtype::f64).to_vector();
  Moments m = moments(v);
  EXPECT_NEAR(m.mean, 0.0, 0.015);    // σ of the mean ≈ 0.0032
  EXPECT_NEAR(m.stddev, 1.0, 0.015);  // σ of the std ≈ 0.0022
  int within_one = 0;
  for (double x : v) within_one += std::abs(x) < 1.0;
  EXPECT_NEAR(static_cast<double>(within_one) / kSamples, 0.6827, 0.01);
  // Shifted and scaled.
  Moments s = moments(rand_normal(Shape{kSamples}, 3.0, 2.0, g, Dtype::f64).to_vector());
  EXPECT_NEAR(s.mean, 3.0, 0.03);
  EXPECT_NEAR(s.stddev, 2.0, 0.03);
}

TEST(Random, BernoulliRate) {
  Generator g(14);
  for (double p : {0.1, 0.3, 0.5, 0.9}) {
    SCOPED_TRACE(p);
    std::vector<double> v = rand_bernoulli(Shape{kSamples}, p, g).to_vector();
    double ones = 0;
    for (double x : v) {
      ASSERT_TRUE(x == 0.0 || x == 1.0) << x;
      ones += x;
    }
    EXPECT_NEAR(ones / kSamples, p, 0.01);  // σ ≤ 0.0016
  }
  EXPECT_EQ(rand_bernoulli(Shape{100}, 0.0, g).to_vector(), std::vector<double>(100, 0.0));
  EXPECT_EQ(rand_bernoulli(Shape{100}, 1.0, g).to_vector(), std::vector<double>(100, 1.0));
  EXPECT_TRUE(throws_error([&] { (void)rand_bernoulli(Shape{2}, 1.5, g); }, {"[bernoulli]", "1.5"}));
  EXPECT_TRUE(throws_error([&] { (void)rand_bernoulli(Shape{2}, -0.1, g); }, {"[bernoulli]"}));
}

TEST(Random, BelowIsInRangeAndCoversIt) {
  Generator g(15);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70'000; ++i) {
    std::uint64_t x = g.below(7);
    ASSERT_LT(x, 7u);
    ++counts[x];
  }
  for (int c : counts) EXPECT_NEAR(c, 10'000, 500);  // σ ≈ 93
  for (int i = 0; i < 100; ++i) ASSERT_EQ(g.below(1), 0u);
  const std::uint64_t big = (std::uint64_t{1} << 63) + 12345;  // rejection matters most here
  int upper = 0;
  for (int i = 0; i < 2000; ++i) {
    std::uint64_t x = g.below(big);
    ASSERT_LT(x, big);
    upper += x >= big / 2;
  }
  EXPECT_NEAR(upper, 1000, 150);
  EXPECT_TRUE(throws_error([&] { (void)g.below(0); }, {"[random]"}));
}

}  // namespace
}  // namespace mograd
