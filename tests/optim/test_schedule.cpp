// StepLR and ReduceLROnPlateau.
#include <gtest/gtest.h>

#include <cmath>

#include "optim/adam.h"
#include "optim/schedule.h"
#include "optim/sgd.h"
#include "tests/optim/optim_test_util.h"

namespace mograd {
namespace {

using test::clone_state;
using test::param;

TEST(StepLR, MultipliesByGammaEveryStepSizeEpochs) {
  Var w = param({1}, {1});
  SGD sgd({{"w", w}}, {.lr = 0.1});
  StepLR sched(sgd, 3, 0.5);
  const double expected[] = {0.1, 0.1, 0.1 * 0.5, 0.1 * 0.5, 0.1 * 0.5, 0.1 * 0.5 * 0.5, 0.1 * 0.5 * 0.5};
  for (int epoch = 1; epoch <= 7; ++epoch) {
    sched.step();
    EXPECT_EQ(sgd.lr(), expected[epoch - 1]) << "after epoch " << epoch;
    EXPECT_EQ(sched.last_epoch(), epoch);
  }
}

TEST(StepLR, StateRoundTrip) {
  Var w = param({1}, {1});
  SGD a({{"w", w}}, {.lr = 1.0}), b({{"w", w}}, {.lr = 1.0});
  StepLR sa(a, 4, 0.1), sb(b, 4, 0.1);
  for (int i = 0; i < 3; ++i) sa.step();
  b.load_state_dict(clone_state(a.state_dict()));
  sb.load_state_dict(clone_state(sa.state_dict()));
  EXPECT_EQ(sb.last_epoch(), 3);
  sa.step();
  sb.step();
  EXPECT_EQ(a.lr(), 0.1);
  EXPECT_EQ(b.lr(), 0.1);
  test::expect_error([&] { sb.load_state_dict({}); }, {"[step_lr]", "'step_lr.last_epoch'", "missing"});
  test::expect_error([&] { StepLR(a, 0); }, {"step_size"});
}

TEST(ReduceLROnPlateau, Chapter5SettingReducesOnTheSixthNonImprovingEpochNotBefore) {
  // lr 1e-3, × 0.95 after 5 epochs without validation improvement.
  Var w = param({1}, {1});
  Adam adam({{"w", w}}, {.lr = 1e-3});
  ReduceLROnPlateau plateau(adam, {.factor = 0.95, .patience = 5});
  EXPECT_FALSE(plateau.step(1.0));  // first epoch: improves on +inf
  EXPECT_EQ(plateau.best(), 1.0);
  for (int bad = 1; bad <= 5; ++bad) {
    EXPECT_FALSE(plateau.step(1.0)) << "non-improving epoch " << bad;
    EXPECT_EQ(adam.lr(), 1e-3) << "non-improving epoch " << bad;
    EXPECT_EQ(plateau.num_bad_epochs(), bad);
  }
  EXPECT_TRUE(plateau.step(1.0));  // the 6th
  EXPECT_EQ(adam.lr(), 1e-3 * 0.95);
  EXPECT_EQ(plateau.num_bad_epochs(), 0);
  // The count starts again: 5 more bad epochs keep the lr, the 6th reduces again.
  for (int bad = 1; bad <= 5; ++bad) EXPECT_FALSE(plateau.step(1.0));
  EXPECT_EQ(adam.lr(), 1e-3 * 0.95);
  EXPECT_TRUE(plateau.step(1.0));
  EXPECT_EQ(adam.lr(), 1e-3 * 0.95 * 0.95);
}

TEST(ReduceLROnPlateau, AnImprovementResetsTheCount) {
  Var w = param({1}, {1});
  Adam adam({{"w", w}}, {.lr = 1e-3});
  ReduceLROnPlateau plateau(adam, {.factor = 0.95, .patience = 5});
  plateau.step(1.0);
  for (int i = 0; i < 5; ++i) plateau.step(2.0);
  EXPECT_EQ(plateau.num_bad_epochs(), 5);
  plateau.step(0.5);  // better
  EXPECT_EQ(plateau.num_bad_epochs(), 0);
  EXPECT_EQ(plateau.best(), 0.5);
  for (int i = 0; i < 5; ++i) plateau.step(0.6);
  EXPECT_EQ(adam.lr(), 1e-3);
  plateau.step(0.6);
  EXPECT_EQ(adam.lr(), 1e-3 * 0.95);
}

TEST(ReduceLROnPlateau, RelativeThresholdOf1e4) {
  // An improvement must beat best · (1 − 1e-4).
  Var w = param({1}, {1});
  SGD sgd({{"w", w}}, {.lr = 1.0});
  ReduceLROnPlateau plateau(sgd, {.patience = 0});
  plateau.step(1.0);
  EXPECT_TRUE(plateau.step(0.99995));  // only 5e-5 better: a bad epoch, and with patience 0 it reduces
  EXPECT_EQ(sgd.lr(), 0.1);
  EXPECT_EQ(plateau.best(), 1.0);
  EXPECT_FALSE(plateau.step(0.9998));  // 2e-4 better: an improvement
  EXPECT_EQ(plateau.best(), 0.9998);
  EXPECT_EQ(sgd.lr(), 0.1);
}

TEST(ReduceLROnPlateau, MinLrCooldownAndMaxMode) {
  Var w = param({1}, {1});
  SGD sgd({{"w", w}}, {.lr = 1.0});
  ReduceLROnPlateau plateau(sgd, {.factor = 0.5, .patience = 0, .cooldown = 2, .min_lr = 0.3});
  plateau.step(1.0);
  EXPECT_TRUE(plateau.step(1.0));
  EXPECT_EQ(sgd.lr(), 0.5);
  EXPECT_FALSE(plateau.step(1.0));  // cooldown
  EXPECT_FALSE(plateau.step(1.0));  // cooldown
  EXPECT_EQ(sgd.lr(), 0.5);
  EXPECT_TRUE(plateau.step(1.0));
  EXPECT_EQ(sgd.lr(), 0.3);  // clamped at min_lr
  plateau.step(1.0);
  plateau.step(1.0);
  EXPECT_FALSE(plateau.step(1.0));  // already at min_lr
  EXPECT_EQ(sgd.lr(), 0.3);

  SGD other({{"w", w}}, {.lr = 1.0});
  ReduceLROnPlateau up(other, {.mode = PlateauMode::max, .factor = 0.5, .patience = 1});
  up.step(0.5);
  up.step(0.6);  // better in max mode
  up.step(0.6);
  EXPECT_EQ(other.lr(), 1.0);
  up.step(0.6);
  EXPECT_EQ(other.lr(), 0.5);
}

TEST(ReduceLROnPlateau, StateRoundTrip) {
  Var w = param({1}, {1});
  Adam a({{"w", w}}, {.lr = 1e-3}), b({{"w", w}}, {.lr = 1e-3});
  ReduceLROnPlateau pa(a, {.factor = 0.95, .patience = 5}), pb(b, {.factor = 0.95, .patience = 5});
  pa.step(1.0);
  for (int i = 0; i < 4; ++i) pa.step(1.5);
  const StateDict s = clone_state(pa.state_dict());
  EXPECT_EQ(s.at("plateau.best").item(), 1.0);
  EXPECT_EQ(s.at("plateau.num_bad_epochs").item(), 4);
  EXPECT_EQ(s.at("plateau.last_epoch").item(), 5);
  EXPECT_EQ(s.at("plateau.best").dtype(), Dtype::f64);
  pb.load_state_dict(s);
  b.load_state_dict(clone_state(a.state_dict()));
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(pa.step(1.2), pb.step(1.2));
    EXPECT_EQ(a.lr(), b.lr());
  }
  EXPECT_EQ(b.lr(), 1e-3 * 0.95);

  // A fresh schedule's best is +inf, and that round-trips too.
  ReduceLROnPlateau fresh(a);
  EXPECT_TRUE(std::isinf(fresh.state_dict().at("plateau.best").item()));
  StateDict wrong = s;
  wrong["plateau.cooldown_counter"] = Tensor::zeros({1}, Dtype::f64);
  test::expect_error([&] { pb.load_state_dict(wrong); }, {"[plateau]", "'plateau.cooldown_counter'", "[1]"});
}

}  // namespace
}  // namespace mograd
