// The non-finite guard every training runs between backward and its optimizer step
// (train/loop/nonfinite_guard.h, TrainingRun::step_ok): it names the loss terms and the
// first parameter whose gradient went bad, stops before anything is written, and with
// skip_nonfinite skips the batch until too many in a row fail.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/linear.h"
#include "layers/sequential.h"
#include "train/loop/nonfinite_guard.h"
#include "train/loop/training_run.h"

namespace mograd {
namespace {

// Two linear layers: parameters 0.weight, 0.bias, 1.weight, 1.bias.
struct Fixture {
  Generator gen{3};
  Sequential model;
  std::shared_ptr<Linear> first = model.emplace<Linear>(3, 4, gen);
  std::shared_ptr<Linear> second = model.emplace<Linear>(4, 1, gen);
  Var x{rand_normal({5, 3}, 0, 1, gen)};
};

TEST(NonfiniteGuard, FiniteStepPasses) {
  Fixture f;
  backward(sum(f.model(f.x)));
  EXPECT_EQ(nonfinite_in_step({{"mse", 0.5}}, f.model.named_parameters()), "");
}

// sqrt at 0 has an infinite slope: the loss is 0, the gradients below it are inf · 0 = NaN.
TEST(NonfiniteGuard, NamesTheParameterWhoseGradientWentBad) {
  Fixture f;
  const Var loss = sum(sqrt(f.first->forward(f.x) * 0.0));
  backward(loss);
  const std::string what = nonfinite_in_step({{"mse", loss.item()}, {"der", 0.25}}, f.model.named_parameters());
  EXPECT_NE(what.find("the loss terms are mse 0, der 0.25"), std::string::npos) << what;
  EXPECT_NE(what.find("the gradient of '0.weight' holds nan at element 0 of 12"), std::string::npos) << what;
  EXPECT_NE(what.find("(2 of 2 parameters' gradients are not finite)"), std::string::npos) << what;
}

TEST(NonfiniteGuard, NamesANonFiniteLossTerm) {
  Fixture f;
  backward(sum(f.model(f.x)));
  const std::string what = nonfinite_in_step({{"mse", 0.1}, {"dis", INFINITY}}, f.model.named_parameters());
  EXPECT_NE(what.find("mse 0.1, dis inf"), std::string::npos) << what;
  EXPECT_NE(what.find("every gradient is finite (4 parameters)"), std::string::npos) << what;
}

TrainingRunOptions options_in(const std::string& dir, bool skip) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  TrainingRunOptions o;
  o.out = dir + "/m.h5";
  o.quiet = true;
  o.skip_nonfinite = skip;
  return o;
}

// A <out>.last.h5 an earlier run left is not this run's "last good checkpoint": before its
// first epoch is saved, the error says this run wrote none.
TEST(NonfiniteGuard, StopsTheRunNamingTheStep) {
  Fixture f;
  const TrainingRunOptions options = options_in(testing::TempDir() + "/nonfinite_stop", false);
  std::ofstream(TrainingRun::last_path(options.out)) << "left by an earlier run";
  TrainingRun run("tiny", options);
  ASSERT_TRUE(run.next_epoch());
  backward(sum(sqrt(f.first->forward(f.x) * 0.0)));
  try {
    run.step_ok(3, {{"loss", 0.0}}, f.model.named_parameters());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("[train tiny] epoch 1 batch 3: not finite: the loss terms are loss 0; the gradient of '0.weight'"),
              std::string::npos) << what;
    EXPECT_NE(what.find("this run has written no checkpoint yet"), std::string::npos) << what;
    EXPECT_EQ(what.find("untouched"), std::string::npos) << what;
    EXPECT_NE(what.find("--skip-nonfinite"), std::string::npos) << what;
  }
}

TEST(NonfiniteGuard, SkipsUntilTooManyInARow) {
  Fixture f;
  TrainingRun run("tiny", options_in(testing::TempDir() + "/nonfinite_skip", true));
  ASSERT_TRUE(run.next_epoch());
  backward(sum(f.model(f.x)));
  const NamedParameters params = f.model.named_parameters();
  EXPECT_TRUE(run.step_ok(1, {{"loss", 1.0}}, params));
  for (std::int64_t i = 0; i < kMaxSkippedInARow; ++i) EXPECT_FALSE(run.step_ok(2 + i, {{"loss", NAN}}, params));
  EXPECT_TRUE(run.step_ok(100, {{"loss", 1.0}}, params));  // a good batch resets the count
  for (std::int64_t i = 0; i < kMaxSkippedInARow; ++i) EXPECT_FALSE(run.step_ok(101 + i, {{"loss", NAN}}, params));
  EXPECT_THROW(run.step_ok(200, {{"loss", NAN}}, params), Error);
}

}  // namespace
}  // namespace mograd
