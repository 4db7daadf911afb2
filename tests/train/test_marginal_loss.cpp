// L_marg (train/models/marginal_loss.h): blind to when a blink falls, not to whether it does,
// nor to a fill that buzzes;
// its gradient against finite differences; and its place in L_G.
#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "tests/support/test_support.h"
#include "train/models/inpaint_loss.h"
#include "train/models/marginal_loss.h"

namespace mograd {
namespace {

using test::random_tensor;

constexpr std::int64_t T = 20;

// No loss distances worth the name: one, always 0 (its truth never moves, so it adds 0).
DistanceMap no_distances(std::int64_t channels) {
  return DistanceMap::linear(Tensor::zeros({1}, Dtype::f64), Tensor::zeros({channels, 1}, Dtype::f64));
}

// One eyelid channel over two windows: at rest at 0.1, with a blink (0.2, 0.9, 0.3) at
// frames `blink_at`.. of window 0 and/or window 1 (−1: none).
Tensor eyelids(std::int64_t blink_at_0, std::int64_t blink_at_1) {
  std::vector<double> x(2 * T, 0.1);
  for (auto [window, at] : {std::pair{0, blink_at_0}, std::pair{1, blink_at_1}})
    if (at >= 0)
      for (std::int64_t k = 0; k < 3; ++k) x[window * T + at + k] = std::vector{0.2, 0.9, 0.3}[k];
  return Tensor::from(x, {2, T, 1}, Dtype::f64);
}

Tensor frames_erased(std::int64_t begin, std::int64_t end) {
  std::vector<double> m(2 * T, 0.0);
  for (std::int64_t w = 0; w < 2; ++w)
    for (std::int64_t t = begin; t < end; ++t) m[w * T + t] = 1;
  return Tensor::from(m, {2, T, 1}, Dtype::f64);
}

double marginal(const Tensor& fill, const Tensor& truth, const Tensor& mask, const Tensor& valid = Tensor()) {
  return marginal_loss(Var(fill), truth, mask, no_distances(1), valid).value().item();
}

double erased_mse(const Tensor& fill, const Tensor& truth, const Tensor& mask) {
  const std::vector<double> f = fill.to_vector(), x = truth.to_vector(), m = mask.to_vector();
  double sum = 0, n = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (m[i] != 0) sum += (f[i] - x[i]) * (f[i] - x[i]), n += 1;
  return sum / n;
}

TEST(MarginalLoss, ABlinkCostsNothingWhereverItFallsAndItsAbsenceCosts) {
  const Tensor mask = frames_erased(5, 16);
  const Tensor truth = eyelids(8, -1);
  // The blink in the other window and later: every value and every step is still there.
  const Tensor moved = eyelids(-1, 11);
  EXPECT_NEAR(marginal(moved, truth, mask), 0.0, 1e-12);
  // The frame-wise mean of the two windows, L_feat's best guess when the timing is unknown:
  // lower MSE than the moved blink, and L_marg says it has lost the blink's depth.
  const Tensor halves = eyelids(8, 8);
  const Tensor mean = Tensor::from(
      [&] {
        std::vector<double> x = halves.to_vector();
        for (double& v : x) v = 0.5 * (v + 0.1);
        return x;
      }(),
      {2, T, 1}, Dtype::f64);
  EXPECT_LT(erased_mse(mean, truth, mask), erased_mse(moved, truth, mask));
  EXPECT_GT(marginal(mean, truth, mask), 0.1);
  // Flat at rest: further still from the truth's distribution.
  EXPECT_GT(marginal(eyelids(-1, -1), truth, mask), marginal(mean, truth, mask));
}

// Two 5-frame windows, wholly erased, whose values and steps are distributed alike, pooled
// over the batch (values 0 ×4, 1 ×5, 2; steps +1 ×4, −1 ×4), but not their changes: the
// truth's are −2, −2, 0, 0, 2, 2, the fill's −2, −2, −2, 0, 2, 2. Only the third term sees
// it: one sorted change off by 2, (2² / 6) over the changes' variance 8/3, halved by the
// second feature (the distance, which never moves).
TEST(MarginalLoss, AFillThatReversesItsStepsMoreOftenThanTheTruthCosts) {
  const Tensor truth = Tensor::from({0, 1, 2, 1, 0, 1, 0, 1, 0, 1}, {2, 5, 1}, Dtype::f64);
  const Tensor fill = Tensor::from({1, 0, 1, 2, 1, 0, 1, 0, 1, 0}, {2, 5, 1}, Dtype::f64);
  const Tensor all = Tensor::full({2, 5, 1}, 1.0, Dtype::f64);
  EXPECT_NEAR(marginal_loss(Var(fill), truth, all, no_distances(1)).value().item(), 0.5 * (4.0 / 6) / (8.0 / 3 + 1e-4),
              1e-9);
  EXPECT_NEAR(marginal_loss(Var(truth), truth, all, no_distances(1)).value().item(), 0.0, 1e-12);
}

TEST(MarginalLoss, OnlyErasedRealFramesCount) {
  const Tensor truth = eyelids(8, -1);
  const Tensor mask = frames_erased(5, 16);
  // The blink outside the gap, in the kept frames: the gap's distribution lacks it.
  EXPECT_GT(marginal(eyelids(1, -1), truth, mask), 0.1);
  // Padding (valid 0) is left out: a blink there is not one the fill has.
  Tensor valid = frames_erased(0, T);
  EXPECT_NEAR(marginal(eyelids(-1, 11), truth, mask, valid), 0.0, 1e-12);
  std::vector<double> v = valid.to_vector();
  for (std::int64_t t = 10; t < T; ++t) v[T + t] = 0;  // window 1 ends at frame 10
  valid = Tensor::from(v, {2, T, 1}, Dtype::f64);
  EXPECT_GT(marginal(eyelids(-1, 11), truth, mask, valid), 0.1);
  // Nothing erased: nothing to compare, and a gradient of zeros.
  Var fill(eyelids(-1, -1), true);
  const Var none = marginal_loss(fill, truth, frames_erased(0, 0), no_distances(1));
  EXPECT_EQ(none.value().item(), 0.0);
}

TEST(MarginalLoss, GradientMatchesFiniteDifferences) {
  constexpr std::int64_t B = 2, N = 2, S = 7;
  const Tensor truth = random_tensor({B, S, N}, 21);
  const Tensor mask = Tensor::from({0, 1, 1, 1, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0}, {B, S, 1}, Dtype::f64);
  const DistanceMap d = DistanceMap::linear(Tensor::full({6}, 0.5), random_tensor({N, 6}, 22));
  const GradcheckResult r = gradcheck([&](const std::vector<Var>& x) { return marginal_loss(x[0], truth, mask, d); },
                                      {random_tensor({B, S, N}, 23)});
  EXPECT_TRUE(r.pass) << r.detail;
}

TEST(MarginalLoss, JoinsTheGeneratorLossByItsWeight) {
  const Tensor truth = eyelids(8, -1), mask = frames_erased(5, 16);
  const Var fill(eyelids(-1, -1), true);
  const Critic zero = [](const Var& y) { return sum(y, {1, 2}) * 0.0; };
  InpaintLossWeights w;
  const GeneratorLoss without = generator_loss(zero, fill, truth, mask, no_distances(1), w);
  EXPECT_EQ(without.marginal, 0.0);
  w.marginal = 3;
  const GeneratorLoss with = generator_loss(zero, fill, truth, mask, no_distances(1), w);
  EXPECT_NEAR(with.marginal, marginal(fill.value(), truth, mask), 1e-12);
  EXPECT_NEAR(with.total.value().item(), without.total.value().item() + 3 * with.marginal, 1e-12);
  // Under the variety loss each draw's L_marg counts, averaged.
  w.variety = 2;
  const Var other(eyelids(-1, 11), true);
  const GeneratorLoss draws = generator_loss_of_draws(zero, {fill, other}, truth, mask, no_distances(1), w);
  EXPECT_NEAR(draws.marginal, 0.5 * with.marginal, 1e-12);  // the moved blink's is 0
}

}  // namespace
}  // namespace mograd
