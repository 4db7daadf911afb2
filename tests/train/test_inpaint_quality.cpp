// A seconds-long training of a small chapter 6 GAN: on held-out windows the discriminator
// must score real sequences above the same sequences with their gaps left unfilled (zeros)
// far more often than chance would, and the generator's fill must beat zero-filling clearly (gap MSE).
//
// The corpus is a simulated speech set (8 subjects × 4 takes of 3 sentences, split by
// subject), not the demo preset: the demo's speech set gives one batch an epoch, too few
// steps for a game. The run is a fixed number of epochs, so the numbers do not depend on
// the machine's load. What made the first attempt fail (the discriminator ranked real
// above unfilled on half the windows; the fill barely beat zeros) and what fixed it is in
// train/models/inpaint_loss.h (the adversarial weight, α_gt on the erased frames) and
// inpaint_gan.h (the critic's distance columns scaled to the weights').
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/ops.h"
#include "autograd/var.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "tests/support/synthetic_corpus.h"
#include "tests/support/test_support.h"
#include "train/data/windows.h"
#include "train/face/rig.h"
#include "train/models/inpaint_inputs.h"
#include "train/models/inpaint_loss.h"
#include "train/models/inpaint_training.h"
#include "train/models/masked_linear_base.h"

namespace mograd {
namespace {

class InpaintQuality : public test::TempDirTest {};

// Mean squared error of `fill` against `truth` over the erased frames of `mask` [B, T, 1].
double gap_mse(const Tensor& fill, const Tensor& truth, const Tensor& mask) {
  const Tensor m = expand(Var(mask), Shape(truth.shape())).value();
  const Tensor d = sub(fill, truth);
  return sum_all(mul(mul(d, d), m)).item() / sum_all(m).item();
}

// 8 subjects × 4 takes of 3 sentences: 6 subjects train, 1 validates, 1 tests.
Dataset quality_corpus() {
  constexpr int kTrainSubjects = 6;
  return test::simulated_corpus(kTrainSubjects + 2, 4, [&](int s, int k, synth::SequenceSpec& spec) {
    spec.id = fmt::format("s{}t{}", s, k);
    spec.subject = fmt::format("s{}", s);
    spec.split = s < kTrainSubjects ? "train" : s == kTrainSubjects ? "val" : "test";
    spec.sentences = 3;
  });
}

// 30 epochs of a small GAN (48-frame windows, 2 × BiLSTM(32)) with `options`' losses.
InpaintTrainResult train_briefly(const Dataset& ds, const InpaintConfig& config, InpaintTrainOptions& options,
                                 const std::string& out) {
  options.batch = 8;
  options.run.out = out;
  options.run.epochs = 30;
  options.run.max_seconds = 60;  // a guard on a slow machine; the run is its epochs
  options.run.quiet = true;
  return train_inpaint(ds, config, options);
}

TEST_F(InpaintQuality, ASecondsLongGanSeparatesRealFromUnfilledAndFillsBetterThanZeros) {
  set_num_threads(1);
  const Dataset ds = quality_corpus();
  InpaintConfig config{.channels = ds.channels, .frames = 48, .hidden = 32};
  InpaintTrainOptions options;
  const InpaintTrainResult r = train_briefly(ds, config, options, path("gan.h5"));
  ASSERT_EQ(r.epochs, options.run.epochs);

  // The last epoch's pair: the best checkpoint is chosen by the generator's validation figures
  // alone, its discriminator is whichever it was then.
  Generator gen(7);
  const InpaintNetworks nets = load_inpaint_networks(TrainingRun::last_path(options.run.out), gen);
  const std::vector<Sequence> test = inpaint_sequences(ds, "test", "speech");
  const std::vector<Window> windows = make_windows(test, config.frames, 0.0);
  ASSERT_GE(windows.size(), 40u);
  const Batch b = make_batch(test, windows, config.frames);
  const Tensor mask = random_frame_mask(static_cast<std::int64_t>(windows.size()), config.frames, gen);
  const InpaintInputs in = make_inpaint_inputs(InpaintGuide::none, b, mask, {}, kInpaintFps, gen);
  const DistanceMap loss_distances = Rig::from_data(*ds.rig, ds.channels).distance_map(kRoleLoss);

  NoGradGuard no_grad;
  const std::vector<double> real = nets.disc->forward(critic_input(Var(b.clean), loss_distances)).value().to_vector();
  const std::vector<double> unfilled = nets.disc->forward(critic_input(Var(in.masked), loss_distances)).value().to_vector();
  std::size_t separated = 0;
  for (std::size_t i = 0; i < real.size(); ++i) separated += real[i] > unfilled[i];
  // A critic that cannot tell them apart ranks each pair right half the time: the bar is
  // three standard deviations of that coin (√n / 2) above its n / 2. The exact count moves
  // with the build's rounding (46 of 58 on the AVX-512 build, 45 on AVX2's); chance is 29 ± 4.
  const double n = static_cast<double>(real.size());
  EXPECT_GE(static_cast<double>(separated), n / 2 + 3 * std::sqrt(n) / 2) << separated << " of " << real.size();

  const Tensor fill = nets.gen->forward(Var(in.masked), Var(in.mask), Var(in.noise), Var()).value();
  const double gan = gap_mse(fill, b.clean, mask), zeros = gap_mse(in.masked, b.clean, mask);
  EXPECT_LT(gan, 0.7 * zeros) << "gap MSE: GAN " << gan << ", zero-filling " << zeros;
  std::printf("epochs %lld in %.1f s, windows %zu, separated %zu/%zu, gap MSE GAN %.4f zero-filling %.4f (%.2fx)\n",
              static_cast<long long>(r.epochs), r.seconds, windows.size(), separated, real.size(), gan, zeros, gan / zeros);
}

// mograd's defaults of `train inpaint` (the line read and added to, squared errors, L_marg
// at 0.1, the checkpoint by error and velocity) against the strongest plain fill of a gap, the straight
// line: on the held-out subject's windows the GAN's gap MSE must be lower. The thesis's whole
// fill from zeros, trained alike, is the test above's and only has to beat zero-filling.
TEST_F(InpaintQuality, ASecondsLongGanOnMogradsDefaultsFillsBetterThanLinearInterpolation) {
  set_num_threads(1);
  const Dataset ds = quality_corpus();
  InpaintConfig config{.channels = ds.channels, .frames = 48, .hidden = 32, .fill = InpaintFill::linear_residual};
  InpaintTrainOptions options;
  options.loss.feat_squared = true;
  options.loss.marginal = 0.1;
  options.select = InpaintSelection::error_and_velocity;
  train_briefly(ds, config, options, path("gan.h5"));

  Generator gen(7);
  const InpaintNetworks nets = load_inpaint_networks(path("gan.h5"), gen);
  const std::vector<Sequence> test = inpaint_sequences(ds, "test", "speech");
  const std::vector<Window> windows = make_windows(test, config.frames, 0.0);
  const Batch b = make_batch(test, windows, config.frames);
  const Tensor mask = random_frame_mask(static_cast<std::int64_t>(windows.size()), config.frames, gen);
  const InpaintInputs in = make_inpaint_inputs(InpaintGuide::none, b, mask, {}, kInpaintFps, gen);
  NoGradGuard no_grad;
  const Tensor fill = nets.gen->forward(Var(in.masked), Var(in.mask), Var(in.noise), Var()).value();
  const double gan = gap_mse(fill, b.clean, mask), linear = gap_mse(masked_linear_base(in.masked, mask), b.clean, mask);
  EXPECT_LT(gan, linear) << "gap MSE: GAN " << gan << ", linear interpolation " << linear;
  std::printf("windows %zu, gap MSE GAN %.4f linear interpolation %.4f (%.2fx)\n", windows.size(), gan, linear,
              gan / linear);
}

}  // namespace
}  // namespace mograd
