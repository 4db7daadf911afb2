// The non-recurrent baselines of Table 4.2 (train/models/nonrecurrent.h, gbt.h): features,
// targets and blend against hand computations, row sampling and standardisation, FC and GBT
// learning something on a tiny synthetic corpus, files that round-trip and bad files that
// fail clearly. ThesisTable42 (disabled) measures the baselines on a thesis-preset file.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <functional>
#include <numeric>

#include "tests/support/test_support.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "train/data/dataset_io.h"
#include "train/data/windows.h"
#include "train/eval/smoothing.h"
#include "train/face/simulator.h"
#include "train/models/gbt.h"
#include "train/models/nonrecurrent.h"

namespace mograd {
namespace {

using test::error_of;

// Two channels over uneven steps Δt = 0.1, 0.2, 0.1 (s): channel 0 moves, channel 1 holds
// 0.5. The clean track is twice the noisy one, so features and targets show which they read.
Sequence hand_sequence() {
  Sequence s;
  s.id = "hand";
  s.fps = 10;
  s.time = Tensor::from({0.0, 0.1, 0.3, 0.4}, {4}, Dtype::f64);
  s.noisy = Tensor::from({0, 0.5, 1, 0.5, 3, 0.5, 2, 0.5}, {4, 2});
  s.clean = Tensor::from({0, 1, 2, 1, 6, 1, 4, 1}, {4, 2});
  return s;
}

void expect_row(const Tensor& t, std::int64_t row, std::int64_t first_col, const std::vector<double>& expected) {
  for (std::size_t j = 0; j < expected.size(); ++j) {
    const double got = t.at({row, first_col + static_cast<std::int64_t>(j)});
    EXPECT_NEAR(got, expected[j], 1e-5 * std::max(1.0, std::abs(expected[j]))) << "row " << row << ", column " << first_col + j;
  }
}

TEST(Nonrecurrent, FeaturesAreCausalBackwardDifferencesOverTheRealTimeSteps) {
  const Tensor f = nonrecurrent_features(hand_sequence());
  ASSERT_EQ(f.shape(), Shape({4, 2 * 9}));
  // By hand, channel 0 (x = 0, 1, 3, 2): x' = 0, 10, 10, −10 (steps 0.1, 0.2, 0.1);
  // x'' = 0, 100, 0, −200; x''' = 0, 1000, −500, −2000; x'''' = 0, 10000, −7500, −15000.
  // Each row: x, x^(1..4)[n], x^(1..4)[n−1].
  expect_row(f, 0, 0, {0, 0, 0, 0, 0, 0, 0, 0, 0});
  expect_row(f, 1, 0, {1, 10, 100, 1000, 10000, 0, 0, 0, 0});
  expect_row(f, 2, 0, {3, 10, 0, -500, -7500, 10, 100, 1000, 10000});
  expect_row(f, 3, 0, {2, -10, -200, -2000, -15000, 10, 0, -500, -7500});
  for (std::int64_t n = 0; n < 4; ++n) expect_row(f, n, 9, {0.5, 0, 0, 0, 0, 0, 0, 0, 0});
}

TEST(Nonrecurrent, TargetsAreForwardDifferencesOfTheCleanTrack) {
  const Tensor y = nonrecurrent_targets(hand_sequence());
  ASSERT_EQ(y.shape(), Shape({4, 2 * 4}));
  // By hand, clean channel 0 (0, 2, 6, 4): x' = 20, 20, −20, 0; x'' = 0, −200, 200, 0;
  // x''' = −2000, 2000, −2000, 0; x'''' = 40000, −20000, 20000, 0 (the last frame repeats).
  expect_row(y, 0, 0, {20, 0, -2000, 40000});
  expect_row(y, 1, 0, {20, -200, 2000, -20000});
  expect_row(y, 2, 0, {-20, 200, -2000, 20000});
  expect_row(y, 3, 0, {0, 0, 0, 0});
  for (std::int64_t n = 0; n < 4; ++n) expect_row(y, n, 4, {0, 0, 0, 0});
}

TEST(Nonrecurrent, GbtRowsAreOneChannelOfOneFrameWithItsContext) {
  const Tensor rows = gbt_features(hand_sequence());
  ASSERT_EQ(rows.shape(), Shape({8, kGbtFeatures}));
  // Frame 2, channel 1: its own features, index 1, Δt[1] = 0.2, the mean of x' over the
  // channels (10 + 0) / 2 and of |x'|.
  expect_row(rows, 2 * 2 + 1, 0, {0.5, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0.2, 5, 5});
  expect_row(rows, 3 * 2 + 0, 0, {2, -10, -200, -2000, -15000, 10, 0, -500, -7500, 0, 0.1, -5, 5});
}

TEST(Nonrecurrent, BlendIntegratesTheEstimateAndLeansOnTheInput) {
  const Sequence s = hand_sequence();
  const Tensor d = Tensor::from({10, 5, 0, 5, -10, 5, 0, 5}, {4, 2});
  const Tensor r = blend_first_derivative(s.noisy, d, frame_deltas(s), 0.5);
  // X_r[n+1] = 0.5 (X_r[n] + Δt[n] X̂'[n]) + 0.5 x_i[n+1], by hand:
  //   channel 0: 0, 0.5(0 + 1) + 0.5 = 1, 0.5(1 + 0) + 1.5 = 2, 0.5(2 − 1) + 1 = 1.5
  //   channel 1: 0.5, 0.5(0.5 + 0.5) + 0.25 = 0.75, 0.5(0.75 + 1) + 0.25 = 1.125, 0.5(1.125 + 0.5) + 0.25 = 1.0625
  const std::vector<std::vector<double>> by_hand = {{0, 0.5}, {1, 0.75}, {2, 1.125}, {1.5, 1.0625}};
  for (std::int64_t n = 0; n < 4; ++n) expect_row(r, n, 0, by_hand[n]);
  const Tensor clipped = clip_unit(r);
  expect_row(clipped, 2, 0, {1, 1});
  expect_row(clipped, 3, 0, {1, 1});
  EXPECT_NE(error_of([&] { blend_first_derivative(s.noisy, d, frame_deltas(s), 1.5); }).find("alpha"), std::string::npos);
}

TEST(Nonrecurrent, AugmentationAddsTheSequenceAtTwiceAndHalfItsRate) {
  const std::vector<Sequence> a = augment_by_resampling({hand_sequence()});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].frames(), 4);
  EXPECT_EQ(a[1].fps, 20);
  EXPECT_EQ(a[1].frames(), 9);  // 0 … 0.4 s every 0.05 s
  EXPECT_EQ(a[2].fps, 5);
  EXPECT_EQ(a[2].frames(), 3);  // 0, 0.2, 0.4 s
}

TEST(Nonrecurrent, SampleRowsKeepsExactlyTheBudgetInOrder) {
  std::vector<Sequence> seqs(3, hand_sequence());  // 4 frames each, 2 rows per frame: 24 rows
  std::int64_t next = 0;
  const RowMaker numbered = [&](const Sequence&, Tensor& x, Tensor& y) {
    x = Tensor::empty(Shape{8, 1});
    for (std::int64_t r = 0; r < 8; ++r) x.data<float>()[r] = static_cast<float>(next++);
    y = x.clone();
  };
  Generator gen(3);
  const RowSample some = sample_rows(seqs, 2, 10, gen, numbered);
  ASSERT_EQ(some.x.shape(), Shape({10, 1}));
  for (std::int64_t i = 1; i < 10; ++i) EXPECT_LT(some.x.at({i - 1, 0}), some.x.at({i, 0}));
  next = 0;
  const RowSample all = sample_rows(seqs, 2, 100, gen, numbered);
  ASSERT_EQ(all.x.shape(), Shape({24, 1}));
  for (std::int64_t i = 0; i < 24; ++i) EXPECT_EQ(all.x.at({i, 0}), i);
}

TEST(Nonrecurrent, ColumnStatsStandardiseAndGiveConstantColumnsUnitScale) {
  Tensor rows = Tensor::from({1, 7, 3, 7, 5, 7}, {3, 2});
  const ColumnStats s = ColumnStats::fit(rows);
  EXPECT_NEAR(s.mean.at({0}), 3, 1e-6);
  EXPECT_NEAR(s.std.at({0}), std::sqrt(8.0 / 3.0), 1e-6);
  EXPECT_EQ(s.std.at({1}), 1.0);
  Tensor z = rows.clone();
  s.standardize(z);
  EXPECT_EQ(z.at({1, 0}), 0.0);
  EXPECT_EQ(z.at({2, 1}), 0.0);
  s.destandardize(z);
  EXPECT_LT(max_abs_diff(z, rows), 1e-6);
}

// --- training on a tiny corpus ----------------------------------------------------------

struct TinyCorpus {
  std::vector<Sequence> train, val, test;
};

// Performance-like sequences of one actor at 60 fps: 3 × 12 s to train, 8 s each to
// validate and test.
const TinyCorpus& tiny_corpus() {
  static const TinyCorpus corpus = [] {
    const Rig rig = standard_rig();
    Generator g(11);
    const synth::SubjectStyle style = synth::sample_subject_style(g);
    TinyCorpus c;
    auto make = [&](const char* split, std::int64_t frames, std::uint64_t seed) {
      synth::SequenceSpec spec;
      spec.id = fmt::format("{}_{}", split, seed);
      spec.subject = "actor";
      spec.split = split;
      spec.group = "performance";
      spec.fps = 60;
      spec.sentences = 0;
      spec.frames = frames;
      spec.store_visemes = false;
      return synth::simulate_sequence(rig, style, spec, seed);
    };
    for (std::uint64_t i = 0; i < 3; ++i) c.train.push_back(make("train", 720, 100 + i));
    c.val.push_back(make("val", 480, 200));
    c.test.push_back(make("test", 480, 300));
    return c;
  }();
  return corpus;
}

// MSE of the estimated first derivatives against the clean ones, and of predicting zero.
std::pair<double, double> derivative_mse(const Tensor& estimate, const Sequence& s) {
  const Tensor truth = slice(nonrecurrent_targets(s).reshape({-1, kBaselineOrder}), 1, 0, 1).reshape(estimate.shape());
  return {mean_squared_error(estimate, truth), mean_squared_error(Tensor::zeros(truth.shape()), truth)};
}

FcOptions tiny_fc() {
  FcOptions o;
  o.hidden = 64;
  o.epochs = 4;
  o.batch = 128;
  return o;
}

GbtOptions tiny_gbt() {
  GbtOptions o;
  o.rounds = 30;
  o.max_depth = 4;
  o.min_child_weight = 10;
  o.max_train_rows = 60'000;
  return o;
}

class NonrecurrentFiles : public test::TempDirTest {};

TEST_F(NonrecurrentFiles, FcLearnsDerivativesAndRoundTrips) {
  const TinyCorpus& c = tiny_corpus();
  std::int64_t epochs = 0;
  const FcBaseline fc = FcBaseline::train(c.train, c.val, tiny_fc(), [&](const BaselineProgress& p) {
    epochs = p.step;
    EXPECT_TRUE(std::isfinite(p.train_loss) && std::isfinite(p.val_loss));
  });
  EXPECT_EQ(epochs, 4);
  const auto [model, zero] = derivative_mse(fc.first_derivatives(c.test[0]), c.test[0]);
  EXPECT_LT(model, zero) << "FC should predict held-out first derivatives better than zeros";

  fc.save(path("fc.h5"));
  const FcBaseline back = FcBaseline::load(path("fc.h5"));
  EXPECT_EQ(back.alpha(), 0.9);
  EXPECT_EQ(max_abs_diff(back.clean(c.test[0]), fc.clean(c.test[0])), 0.0);
}

TEST_F(NonrecurrentFiles, GbtLearnsDerivativesDeterministicallyAndRoundTrips) {
  const TinyCorpus& c = tiny_corpus();
  const GbtBaseline gbt = GbtBaseline::train(c.train, c.val, tiny_gbt());
  EXPECT_GT(gbt.rounds(), 0);
  const Tensor d = gbt.first_derivatives(c.test[0]);
  const auto [model, zero] = derivative_mse(d, c.test[0]);
  EXPECT_LT(model, zero) << "GBT should predict held-out first derivatives better than zeros";
  EXPECT_EQ(max_abs_diff(GbtBaseline::train(c.train, c.val, tiny_gbt()).first_derivatives(c.test[0]), d), 0.0)
      << "the same seed and thread count should give the same trees";

  gbt.save(path("gbt.json"));
  const GbtBaseline back = GbtBaseline::load(path("gbt.json"));
  EXPECT_EQ(back.alpha(), 0.97);
  EXPECT_EQ(back.rounds(), gbt.rounds());
  EXPECT_EQ(max_abs_diff(back.clean(c.test[0]), gbt.clean(c.test[0])), 0.0);
}

TEST_F(NonrecurrentFiles, BadModelFilesFailNamingTheFile) {
  const std::string junk = path("junk.bin"), foreign = path("foreign.json"), missing = path("missing.json");
  std::ofstream(junk) << "not a model";
  std::ofstream(foreign) << R"({"learner": 1})";
  for (const std::string& file : {junk, missing}) {
    const std::string e = error_of([&] { FcBaseline::load(file); });
    EXPECT_NE(e.find(file), std::string::npos) << e;
  }
  std::string e = error_of([&] { GbtBaseline::load(junk); });
  EXPECT_NE(e.find(junk + ": not a GBT baseline model"), std::string::npos) << e;
  e = error_of([&] { GbtBaseline::load(missing); });
  EXPECT_NE(e.find(missing + ": cannot open"), std::string::npos) << e;
  e = error_of([&] { GbtBaseline::load(foreign); });
  // JSON, but not XGBoost's model: refused by the file's checks (gbt_file.h), before XGBoost.
  EXPECT_NE(e.find(foreign + ": expected an object holding 'learner_model_param'"), std::string::npos) << e;
}

// --- Table 4.2 on the thesis preset (run by hand) -----------------------------------------
//   build/train/mograd synth --preset thesis --out /tmp/thesis.h5
//   MOGRAD_THESIS_DATA=/tmp/thesis.h5 build/tests/train/test_train
//       --gtest_also_run_disabled_tests --gtest_filter='*ThesisTable42*'   (one line)
// Trains both baselines with their default options on the performance group's train split
// (validating on val) and prints the test split's MSE of each method.
TEST(Nonrecurrent, DISABLED_ThesisTable42) {
  const char* file = std::getenv("MOGRAD_THESIS_DATA");
  if (!file) GTEST_SKIP() << "set MOGRAD_THESIS_DATA to a `mograd synth --preset thesis` file";
  std::vector<Sequence> performance;
  for (Sequence& s : read_dataset(file).sequences)
    if (s.group == "performance") performance.push_back(std::move(s));
  const std::vector<Sequence> train = select_split(performance, "train"), val = select_split(performance, "val"),
                              test = select_split(performance, "test");
  // Frame-weighted MSE over the test sequences, as the thesis's table reports it.
  auto test_mse = [&](const std::function<Tensor(const Sequence&)>& method) {
    double sum = 0;
    std::int64_t n = 0;
    for (const Sequence& s : test) {
      sum += mean_squared_error(method(s), s.clean) * static_cast<double>(s.clean.numel());
      n += s.clean.numel();
    }
    return sum / static_cast<double>(n);
  };
  auto seconds = [](auto start) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  auto frames = [](const std::vector<Sequence>& seqs) {
    return std::accumulate(seqs.begin(), seqs.end(), 0LL, [](long long a, const Sequence& s) { return a + s.frames(); });
  };
  std::printf("threads %d; performance frames: train %lld, val %lld, test %lld\n", num_threads(), frames(train), frames(val),
              frames(test));
  const auto report = [](const char* who) {
    return [who](const BaselineProgress& p) {
      std::printf("  %s %lld/%lld train %.4f val %.4f%s %.1fs\n", who, static_cast<long long>(p.step), static_cast<long long>(p.steps),
                  p.train_loss, p.val_loss, p.best ? " *" : "", p.seconds);
      std::fflush(stdout);
    };
  };
  auto t = std::chrono::steady_clock::now();
  const FcBaseline fc = FcBaseline::train(train, val, {}, report("fc"));
  const double fc_s = seconds(t);
  t = std::chrono::steady_clock::now();
  const GbtBaseline gbt = GbtBaseline::train(train, val, {}, report("gbt"));
  const double gbt_s = seconds(t);
  std::printf("| method | test MSE | training |\n| --- | --- | --- |\n");
  std::printf("| raw input | %.5f | |\n", test_mse([](const Sequence& s) { return s.noisy; }));
  std::printf("| FC | %.5f | %.1f s |\n", test_mse([&](const Sequence& s) { return fc.clean(s); }), fc_s);
  std::printf("| FC + clip | %.5f | |\n", test_mse([&](const Sequence& s) { return clip_unit(fc.clean(s)); }));
  std::printf("| GBT | %.5f | %.1f s (%lld rounds) |\n", test_mse([&](const Sequence& s) { return gbt.clean(s); }), gbt_s,
              static_cast<long long>(gbt.rounds()));
  std::printf("| GBT + clip | %.5f | |\n", test_mse([&](const Sequence& s) { return clip_unit(gbt.clean(s)); }));
}

}  // namespace
}  // namespace mograd
