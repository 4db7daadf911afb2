// The chapter 4 cleaner: its configuration, its structure (the residual start, the loop,
// the variants), its loss, a short training that must beat the raw input and smoothing on
// held-out sequences, and resuming a training.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "tests/support/module_support.h"
#include "tests/support/synthetic_corpus.h"
#include "tests/support/test_support.h"
#include "train/data/windows.h"
#include "train/eval/cleaner_eval.h"
#include "train/eval/smoothing.h"
#include "train/face/simulator.h"
#include "train/models/cleaner.h"
#include "train/models/cleaner_loss.h"
#include "train/models/cleaner_stream.h"
#include "train/models/cleaner_training.h"

namespace mograd {
namespace {

using test::error_of;

// Random weights in [−0.2, 0.2], as a trained model has (the output layer starts at zero).
void randomize(Cleaner& model, Generator& gen) { test::randomize_parameters(model, gen, 0.2); }

// A small corpus from the simulator: performance takes at 30 fps, split by subject.
Dataset tiny_corpus(int train_subjects, double seconds) {
  return test::simulated_corpus(train_subjects + 2, 2, [&](int s, int take, synth::SequenceSpec& spec) {
    const char* held_out[] = {"val", "test"};
    spec.id = "s" + std::to_string(s) + "_" + std::to_string(take);
    spec.subject = "subject" + std::to_string(s);
    spec.split = s < train_subjects ? "train" : held_out[s - train_subjects];
    spec.group = "performance";
    spec.fps = 30.0;
    spec.sentences = 0;
    spec.frames = static_cast<std::int64_t>(seconds * spec.fps);
    spec.store_visemes = false;
  });
}

TEST(CleanerConfig, RoundTripsThroughCheckpointConfig) {
  CleanerConfig c{.channels = test::channel_names(3), .layers = 3, .hidden = 16, .order = 2, .dropout = 0.25,
                  .variant = CleanerVariant::no_loop};
  std::map<std::string, std::string> m;
  c.output = CleanerOutput::anchored;
  c.cell = RecurrentCellKind::gru;
  c.write_to(m);
  const CleanerConfig r = CleanerConfig::read_from(m, "x.h5");
  EXPECT_EQ(r.output, CleanerOutput::anchored);
  EXPECT_EQ(r.cell, RecurrentCellKind::gru);
  EXPECT_TRUE(r.first_cell_residual);
  EXPECT_EQ(CleanerConfig{}.output, CleanerOutput::derivative);  // the thesis's form is the default
  // A checkpoint from before the choice existed is the anchored form it was trained as, and
  // one from before the first cell's residual has none (its weights have no projection), and
  // one from before the cell could be chosen has LSTM cells.
  std::map<std::string, std::string> old = m;
  old.erase("cleaner.output");
  old.erase("cleaner.first_residual");
  old.erase("cleaner.cell");
  EXPECT_EQ(CleanerConfig::read_from(old, "x.h5").output, CleanerOutput::anchored);
  EXPECT_FALSE(CleanerConfig::read_from(old, "x.h5").first_cell_residual);
  EXPECT_EQ(CleanerConfig::read_from(old, "x.h5").cell, RecurrentCellKind::lstm);
  old["cleaner.cell"] = "rnn";
  EXPECT_NE(error_of([&] { CleanerConfig::read_from(old, "x.h5"); }).find("rnn"), std::string::npos);
  old.erase("cleaner.cell");
  old["cleaner.first_residual"] = "dense";
  EXPECT_THROW(CleanerConfig::read_from(old, "x.h5"), Error);
  old.erase("cleaner.first_residual");
  old["cleaner.output"] = "delta";
  EXPECT_THROW(CleanerConfig::read_from(old, "x.h5"), Error);
  EXPECT_EQ(r.channels, c.channels);
  EXPECT_EQ(r.layers, 3);
  EXPECT_EQ(r.hidden, 16);
  EXPECT_EQ(r.order, 2);
  EXPECT_DOUBLE_EQ(r.dropout, 0.25);
  EXPECT_EQ(r.variant, CleanerVariant::no_loop);
  m["cleaner.layers"] = "two";
  const std::string e = error_of([&] { CleanerConfig::read_from(m, "x.h5"); });
  EXPECT_NE(e.find("x.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("cleaner.layers"), std::string::npos) << e;
  m["cleaner.layers"] = "3";
  m.erase("cleaner.hidden");
  EXPECT_NE(error_of([&] { CleanerConfig::read_from(m, "x.h5"); }).find("no 'cleaner.hidden'"), std::string::npos);
}

TEST(CleanerConfig, InputFeaturesFollowTheVariant) {
  CleanerConfig c{.channels = test::channel_names(34), .order = 1};
  EXPECT_EQ(c.input_features(), 34 * 3);  // x̂, x̂', x_c
  c.variant = CleanerVariant::no_loop;
  EXPECT_EQ(c.input_features(), 34);  // x_c
  c.variant = CleanerVariant::no_corrective;
  EXPECT_EQ(c.input_features(), 34 * 4);  // x̂, x̂', u, u'
  c.variant = CleanerVariant::no_loop_no_corrective;
  EXPECT_EQ(c.input_features(), 34 * 2);  // u, u'
}

// The anchored output with its correction at zero (as constructed): x̂[n+1] = x̂[n] + Δt·x_c =
// x_i[n+1], the identity at any frame rate, uneven steps included.
TEST(Cleaner, UntrainedAnchoredCleanerReturnsItsInput) {
  Generator gen(1);
  Cleaner model(CleanerConfig{.channels = test::channel_names(4), .layers = 2, .hidden = 8, .output = CleanerOutput::anchored}, gen);
  model.eval();
  const Tensor x = test::random_tensor({9, 4}, 3, 0.0, 1.0, Dtype::f32);
  const Tensor dt = Tensor::from({0.01, 0.02, 0.005, 0.03, 0.01, 0.01, 0.04, 0.01, 0.01}, {9}, Dtype::f64);
  EXPECT_LT(max_abs_diff(model.clean(x, dt), x), 1e-5);
}

// Standardisation that is not the identity, as fit_normalisation leaves it.
void set_statistics(Cleaner& model, Generator& gen) {
  for (auto& [name, t] : model.named_buffers()) {
    float* p = t.data<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) p[i] = static_cast<float>(gen.uniform(0.5, 1.5));
  }
}

// Cells that add nothing (zero weights: c and h stay 0), so only the linear path is left.
void silence_cells(Cleaner& model) {
  for (auto& [name, p] : model.named_parameters())
    if (name.rfind("out", 0) != 0 && name.rfind("in_proj", 0) != 0) {
      Tensor t = p.value();  // shares the parameter's buffer
      fill_(t, 0.0);
    }
}

// The derivative output after start_from_the_input passes its identity signal through: with
// silent cells, the corrective variants return their input (x̂' = x_c) and the open-loop ones
// integrate the input's own derivative (x̂' = u'), which gives the input as well — for both
// widths of the first cell (projected residual, and identity residual when F = H), and both
// cells (a GRU with zero weights keeps h = 0 too).
TEST(Cleaner, DerivativeOutputStartsFromItsInput) {
  for (RecurrentCellKind cell : {RecurrentCellKind::lstm, RecurrentCellKind::gru})
  for (CleanerVariant v : {CleanerVariant::full, CleanerVariant::no_loop, CleanerVariant::no_corrective,
                           CleanerVariant::no_loop_no_corrective})
    for (std::int64_t hidden : {8, 4}) {
      Generator gen(1);
      Cleaner model(CleanerConfig{.channels = test::channel_names(4), .layers = 2, .hidden = hidden, .variant = v, .cell = cell}, gen);
      set_statistics(model, gen);
      silence_cells(model);
      model.start_from_the_input();
      model.eval();
      const Tensor x = test::random_tensor({9, 4}, 3, 0.0, 1.0, Dtype::f32);
      const Tensor dt = Tensor::from({0.01, 0.02, 0.005, 0.03, 0.01, 0.01, 0.04, 0.01, 0.01}, {9}, Dtype::f64);
      EXPECT_LT(max_abs_diff(model.clean(x, dt), x), 1e-5)
          << cleaner_variant_name(v) << " hidden " << hidden << " " << recurrent_cell_name(cell);
    }
}

// Untrained (constructed, zero dense layer), the derivative output holds the first frame: it
// is start_from_the_input that makes it follow the input.
TEST(Cleaner, DerivativeOutputWithoutItsStartHoldsTheFirstFrame) {
  Generator gen(1);
  Cleaner model(CleanerConfig{.channels = test::channel_names(2), .hidden = 8}, gen);
  model.eval();
  const Tensor x = test::random_tensor({6, 2}, 4, 0.0, 1.0, Dtype::f32);
  const Tensor out = model.clean(x, Tensor::full({6}, 0.02, Dtype::f64));
  for (std::int64_t n = 0; n < 6; ++n) EXPECT_LT(max_abs_diff(slice(out, 0, n, n + 1), slice(x, 0, 0, 1)), 1e-6) << n;
  EXPECT_GT(max_abs_diff(out, x), 0.1);
}

// The open-loop anchored variant integrates its input's derivative: untrained, it too
// follows the input increments — but an error it makes is never corrected (no x̂ in its inputs).
TEST(Cleaner, OpenLoopVariantIntegratesTheInputDerivative) {
  Generator gen(1);
  Cleaner model(CleanerConfig{.channels = test::channel_names(2), .hidden = 8, .variant = CleanerVariant::no_loop_no_corrective,
                              .output = CleanerOutput::anchored},
                gen);
  model.eval();
  const Tensor x = test::random_tensor({6, 2}, 4, 0.0, 1.0, Dtype::f32);
  const Tensor dt = Tensor::full({6}, 0.02, Dtype::f64);
  EXPECT_LT(max_abs_diff(model.clean(x, dt), x), 1e-5);
}

// Cleaner::clean (the streamed inference engine) against Cleaner::forward (the autograd
// graph training differentiates) for every variant, K = 1 and 2, with a residual layer, and
// both cells.
TEST(Cleaner, WindowForwardMatchesWholeSequenceCleaning) {
  for (RecurrentCellKind cell : {RecurrentCellKind::lstm, RecurrentCellKind::gru})
  for (CleanerOutput output : {CleanerOutput::anchored, CleanerOutput::derivative})
  for (CleanerVariant v : {CleanerVariant::full, CleanerVariant::no_loop, CleanerVariant::no_corrective,
                           CleanerVariant::no_loop_no_corrective})
    for (std::int64_t order : {1, 2}) {
      Generator gen(2);
      Cleaner model(
          CleanerConfig{.channels = test::channel_names(3), .hidden = 8, .order = order, .variant = v, .output = output, .cell = cell},
          gen);
      randomize(model, gen);
      set_statistics(model, gen);
      model.eval();
      const Tensor x = test::random_tensor({7, 3}, 5, 0.0, 1.0, Dtype::f32);
      const Tensor dt = Tensor::from({1.0 / 60, 1.0 / 30, 1.0 / 120, 1.0 / 60, 1.0 / 50, 1.0 / 60, 1.0 / 60}, {7});
      const Tensor whole = model.clean(x, dt);
      NoGradGuard no_grad;
      const Tensor window = model.forward(x.reshape({7, 1, 3}), dt.to(Dtype::f32).reshape({7, 1, 1})).estimate.value();
      const std::string what =
          fmt::format("{} K={} {} {}", cleaner_variant_name(v), order, cleaner_output_name(output), recurrent_cell_name(cell));
      EXPECT_LT(max_abs_diff(window.reshape({7, 3}), whole), 2e-6 * (1 + max_abs_diff(whole, Tensor::zeros(whole.shape())))) << what;
      EXPECT_GT(max_abs_diff(whole, x), 1e-3) << what << ": trained-like weights change the input";
    }
}

// L = L_MSE + w_der L_der + w_dis L_dis against a hand computation on 3 frames, 1 channel.
TEST(CleanerLoss, MatchesTheThesisFormula) {
  const Tensor clean = Tensor::from({0.0, 0.5, 1.0}, {3, 1, 1});
  const Tensor noisy = Tensor::from({0.0, 0.2, 0.6}, {3, 1, 1});
  const Tensor dt = Tensor::from({0.5, 0.5, 0.5}, {3, 1, 1});
  Cleaner::Output out{Var(Tensor::from({0.0, 0.4, 0.7}, {3, 1, 1})), Var(Tensor::from({0.8, 0.6}, {2, 1, 1}))};
  const DistanceMap a = DistanceMap::linear(Tensor::from({0.3}, {1}), Tensor::from({2.0}, {1, 1}));  // d = 0.3 + 2 x
  const CleanerLoss l = cleaner_loss(out, clean, noisy, dt, a, 1, {.der = 0.01, .dis = 0.1, .alpha_dis = 0.8});
  const double mse = (0.1 * 0.1 + 0.3 * 0.3) / 2;           // frames 1, 2
  const double der = ((1.0 - 0.8) * (1.0 - 0.8) + (1.0 - 0.6) * (1.0 - 0.6)) / 2;  // gt' = 1, 1
  const double dis = 4 * mse + 0.8 * 4 * ((0.2 - 0.4) * (0.2 - 0.4) + (0.6 - 0.7) * (0.6 - 0.7)) / 2;
  EXPECT_NEAR(l.mse, mse, 1e-7);
  EXPECT_NEAR(l.der, der, 1e-6);
  EXPECT_NEAR(l.dis, dis, 1e-6);
  EXPECT_NEAR(l.total.value().item(), mse + 0.01 * der + 0.1 * dis, 1e-6);
}

// The loop is differentiable: the gradient reaches every weight through the feedback.
TEST(Cleaner, GradientReachesEveryParameterThroughTheLoop) {
  Generator gen(3);
  Cleaner model(CleanerConfig{.channels = test::channel_names(3), .hidden = 8, .dropout = 0.0}, gen);
  randomize(model, gen);
  const Tensor x = test::random_tensor({5, 2, 3}, 6, 0.0, 1.0, Dtype::f32);
  const Tensor dt = Tensor::full({5, 2, 1}, 0.02);
  const CleanerLoss l = cleaner_loss(model.forward(x, dt), add_scalar(x, 0.1), x, dt, {}, 1, {});
  backward(l.total);
  for (auto& [name, p] : model.named_parameters()) {
    ASSERT_TRUE(p.grad().defined()) << name;
    EXPECT_GT(max_abs_diff(p.grad().value(), Tensor::zeros(p.value().shape())), 0.0) << name;
  }
}

TEST(CleanerStream, StreamingEqualsWholeSequenceAndRejectsBadSteps) {
  Generator gen(4);
  Cleaner model(CleanerConfig{.channels = test::channel_names(3), .hidden = 8}, gen);
  randomize(model, gen);
  const Tensor x = test::random_tensor({20, 3}, 7, 0.0, 1.0, Dtype::f32);
  const Tensor dt = Tensor::from(std::vector<double>(20, 1.0 / 30), {20}, Dtype::f64);
  model.eval();
  const Tensor whole = model.clean(x, dt);
  CleanerStream stream(model);
  for (std::int64_t n = 0; n < 20; ++n) {
    const auto out = stream.step({x.data<float>() + n * 3, 3}, 1.0 / 30);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(out[c], whole.data<float>()[n * 3 + c]) << n;
  }
  const std::vector<float> frame(3, 0.5f);
  EXPECT_NE(error_of([&] { stream.step(frame, 0.0); }).find("time step is 0"), std::string::npos);
  EXPECT_NE(error_of([&] { stream.step(std::vector<float>(2, 0.f), 0.1); }).find("2 values"), std::string::npos);
}

// bf16 weights change the numbers by their rounding only; reset() starts a new take.
TEST(CleanerStream, Bf16WeightsStayCloseToFloat32AndResetStartsOver) {
  for (RecurrentCellKind cell : {RecurrentCellKind::lstm, RecurrentCellKind::gru}) {
  SCOPED_TRACE(recurrent_cell_name(cell));
  Generator gen(5);
  Cleaner model(CleanerConfig{.channels = test::channel_names(3), .layers = 3, .hidden = 32, .cell = cell}, gen);
  randomize(model, gen);
  const Tensor x = test::random_tensor({40, 3}, 8, 0.0, 1.0, Dtype::f32);
  const Tensor dt = Tensor::from(std::vector<double>(40, 1.0 / 60), {40}, Dtype::f64);
  const Tensor f32 = model.clean(x, dt), bf16 = model.clean(x, dt, WeightFormat::bf16);
  const double moved = max_abs_diff(f32, x), rounding = max_abs_diff(bf16, f32);
  EXPECT_GT(rounding, 0.0) << "bf16 weights are not the float32 ones";
  EXPECT_LT(rounding, 0.02 * moved) << "the cleaner moved the input by " << moved;
  CleanerStream stream(model, WeightFormat::bf16);
  // Half the bytes, but for padding: bf16 packs 16 columns a packet on every ISA, so the
  // output layer's 3 columns take 16 × (H + 1) values where SSE2's float32 takes 4 × H.
  const double output_padding = 16.0 * (32 + 1) * 2;
  EXPECT_LT(stream.weight_bytes(), CleanerStream(model).weight_bytes() * 0.51 + output_padding);
  for (std::int64_t n = 0; n < 10; ++n) stream.step({x.data<float>() + n * 3, 3}, 1.0 / 60);
  stream.reset();
  for (std::int64_t n = 0; n < 40; ++n) {
    const auto out = stream.step({x.data<float>() + n * 3, 3}, 1.0 / 60);
    for (int c = 0; c < 3; ++c) ASSERT_EQ(out[c], bf16.data<float>()[n * 3 + c]) << n;
  }
  }
}

// The units cut into slices run by their own threads (two cores streaming half the weights
// each) give the same bits as one slice, in both formats.
TEST(CleanerStream, SlicesOnThreadsGiveTheSameBitsAsOne) {
  set_num_threads(2);
  for (RecurrentCellKind cell : {RecurrentCellKind::lstm, RecurrentCellKind::gru}) {
  Generator gen(6);
  Cleaner model(CleanerConfig{.channels = test::channel_names(3), .layers = 3, .hidden = 64, .cell = cell}, gen);
  randomize(model, gen);
  const Tensor x = test::random_tensor({30, 3}, 9, 0.0, 1.0, Dtype::f32);
  for (WeightFormat format : {WeightFormat::f32, WeightFormat::bf16}) {
    CleanerStream one(model, format, 1), two(model, format, 2), three(model, format, 3);
    for (std::int64_t n = 0; n < 30; ++n) {
      const std::span<const float> frame{x.data<float>() + n * 3, 3};
      const auto a = one.step(frame, 1.0 / 60), b = two.step(frame, 1.0 / 60), c = three.step(frame, 1.0 / 60);
      for (int ch = 0; ch < 3; ++ch) {
        ASSERT_EQ(a[ch], b[ch]) << recurrent_cell_name(cell) << " " << weight_format_name(format) << " frame " << n;
        ASSERT_EQ(a[ch], c[ch]) << recurrent_cell_name(cell) << " " << weight_format_name(format) << " frame " << n;
      }
    }
  }
  }
  set_num_threads(1);
}

// Seconds of training on a tiny corpus beat the raw input and every smoothing baseline on
// subjects it never saw.
class CleanerTraining : public test::TempDirTest {};

TEST_F(CleanerTraining, BeatsRawInputAndSmoothingOnHeldOutSubjects) {
  set_num_threads(1);
  const Dataset ds = tiny_corpus(4, 60.0);
  CleanerTrainOptions opt;
  opt.run.out = path("cleaner.h5");
  opt.run.epochs = 12;
  opt.run.quiet = true;
  opt.batch = 16;
  CleanerConfig config{.channels = ds.channels, .layers = 1, .hidden = 64};
  const CleanerTrainResult r = train_cleaner(ds, "performance", config, opt);
  EXPECT_GT(r.best_epoch, 1);

  Generator gen(1);
  auto model = load_cleaner(opt.run.out, gen);
  const std::vector<Sequence> test = cleaner_sequences(ds, "test", "performance");
  std::vector<CleanerMethod> methods{
      {"raw", "", "", NAN, [](const Sequence& s) { return s.noisy; }},
      {"exp_0.3", "", "", NAN, [](const Sequence& s) { return exponential_smoothing(s.noisy, 0.3); }},
      {"exp_0.8", "", "", NAN, [](const Sequence& s) { return exponential_smoothing(s.noisy, 0.8); }},
      {"gauss_1", "", "", NAN, [](const Sequence& s) { return gaussian_smoothing(s.noisy, 1.0); }},
      {"gauss_5", "", "", NAN, [](const Sequence& s) { return gaussian_smoothing(s.noisy, 5.0); }},
      {"ours", "", "", NAN, cleaner_method(*model, false)}};
  const std::vector<MethodScore> scores = score_methods(test, methods, nullptr);
  const double ours = scores.back().mse;
  for (std::size_t i = 0; i + 1 < scores.size(); ++i) {
    std::printf("  %-8s MSE %.6f\n", scores[i].method->name.c_str(), scores[i].mse);
    EXPECT_LT(ours, scores[i].mse) << "ours " << ours << " vs " << scores[i].method->name << " " << scores[i].mse;
  }
  std::printf("  ours     MSE %.6f (best epoch %lld)\n", ours, static_cast<long long>(r.best_epoch));
  // Streaming bf16 weights keeps the test error within 2 % of float32's (issue 8).
  const std::vector<CleanerMethod> bf16{{"ours_bf16", "", "", NAN, cleaner_method(*model, false, WeightFormat::bf16)}};
  const double ours_bf16 = score_methods(test, bf16, nullptr).front().mse;
  std::printf("  bf16     MSE %.6f\n", ours_bf16);
  EXPECT_LT(std::fabs(ours_bf16 - ours), 0.02 * ours);
}

// Two epochs, then two more resumed from the last checkpoint, log the same losses as four
// in one go (same seed, same thread count): weights, optimizer and generator are restored.
TEST_F(CleanerTraining, ResumedTrainingContinuesExactly) {
  set_num_threads(1);
  const Dataset ds = tiny_corpus(2, 12.0);
  CleanerConfig config{.channels = ds.channels, .layers = 1, .hidden = 16};
  auto train = [&](const std::string& out, std::int64_t epochs, bool resume) {
    CleanerTrainOptions opt;
    opt.run.out = out;
    opt.run.epochs = epochs;
    opt.run.resume = resume;
    opt.run.quiet = true;
    opt.batch = 8;
    train_cleaner(ds, "", config, opt);
  };
  train(path("straight.h5"), 4, false);
  train(path("resumed.h5"), 2, false);
  train(path("resumed.h5"), 4, true);
  auto losses = [&](const std::string& log) {
    std::ifstream in(log);
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);) {
      std::stringstream ss(line);
      std::string epoch, seconds, rest;
      std::getline(ss, epoch, ',');
      std::getline(ss, seconds, ',');
      std::getline(ss, rest);
      rows.push_back(epoch + "," + rest);  // everything but the wall time
    }
    return rows;
  };
  const auto straight = losses(path("straight.log.csv")), resumed = losses(path("resumed.log.csv"));
  ASSERT_EQ(straight.size(), 5u);  // header + 4 epochs
  EXPECT_EQ(resumed, straight);
  EXPECT_NE(error_of([&] { train(path("nothing.h5"), 2, true); }).find("nothing to resume"), std::string::npos);
}

}  // namespace
}  // namespace mograd
