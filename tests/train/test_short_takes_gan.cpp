// Takes shorter than the ch. 6 GAN's window are padded, not refused (issue 21 item 6): a
// corpus of short takes trains; the gaps lie inside the real frames; what the padding holds
// changes neither the losses nor the generator's gradients; eval scores the real frames only.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "autograd/engine.h"
#include "tests/support/brief_gan_training.h"
#include "tests/support/synthetic_corpus.h"
#include "tests/support/test_support.h"
#include "tensor/ops_elementwise.h"
#include "train/eval/inpaint_eval.h"
#include "train/models/inpaint_training.h"
#include "train/models/inpaint_training_chunks.h"

namespace mograd {
namespace {

constexpr std::int64_t kWindow = 48;

// One subject per split, takes of `frames` frames at the GAN's 25 fps (no resampling).
Dataset short_takes(std::int64_t frames) {
  const char* splits[] = {"train", "val", "test"};
  return test::simulated_corpus(3, 3, [&](int s, int k, synth::SequenceSpec& spec) {
    spec.id = fmt::format("s{}_{}", s, k);
    spec.subject = fmt::format("s{}", s);
    spec.split = splits[s];
    spec.group = "performance";
    spec.sentences = 0;
    spec.frames = frames + 5 * k;
  });
}

// The frames where `padding` ([B, T, 1]) is 0 set to `value` in the clean and noisy tracks.
void overwrite_padding(Batch& b, const Tensor& padding, float value) {
  const std::int64_t n = b.clean.shape()[0] * b.clean.shape()[1], C = b.clean.shape()[2];
  for (std::int64_t i = 0; i < n; ++i)
    if (padding.data<float>()[i] == 0.0f)
      for (std::int64_t c = 0; c < C; ++c) b.clean.data<float>()[i * C + c] = b.noisy.data<float>()[i * C + c] = value;
}

class ShortTakesGan : public test::TempDirTest {};

TEST_F(ShortTakesGan, TrainsValidatesAndEvaluatesOnTakesShorterThanItsWindow) {
  const Dataset ds = short_takes(30);
  InpaintConfig config{.channels = ds.channels, .frames = kWindow, .hidden = 8};
  InpaintTrainOptions options;
  options.group = "performance";
  options.batch = 4;
  test::train_gan_briefly(ds, config, options, path("gan.h5"));

  // Eval: one case per take, its gap inside the real frames; the score reads the gap alone,
  // so a fill whose padding is garbage scores as the same fill with the truth's padding.
  const std::vector<Sequence> test = inpaint_sequences(ds, "test", "performance");
  const std::vector<GapCase> cases = place_gaps(test, kWindow, 10, 7);
  ASSERT_EQ(cases.size(), test.size());
  for (const GapCase& c : cases) EXPECT_LE(c.gap.end + 2, real_frames(test, c.window, kWindow));
  Generator gen(7);
  const InpaintNetworks nets = load_inpaint_networks(path("gan.h5"), gen);
  std::vector<Tensor> fills = generator_gap_fills(*nets.gen, InpaintGuide::none, test, cases, kWindow, DistanceMap(), gen);
  const GapScore clean_padding = score_gap_fills(test, cases, fills, kWindow, nullptr, kInpaintFps);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::int64_t real = real_frames(test, cases[i].window, kWindow), C = fills[i].shape()[1];
    for (std::int64_t k = real * C; k < kWindow * C; ++k) fills[i].data<float>()[k] = 9.0f;
  }
  const GapScore garbage_padding = score_gap_fills(test, cases, fills, kWindow, nullptr, kInpaintFps);
  EXPECT_EQ(garbage_padding.mse, clean_padding.mse);
  EXPECT_EQ(garbage_padding.velocity.mean, clean_padding.velocity.mean);
  // A take too short for the gap and its two kept frames either side gives no case: of 30,
  // 35 and 40 frames, a 30-frame gap fits the two longer ones.
  EXPECT_EQ(place_gaps(test, kWindow, 30, 7).size(), 2u);
}

TEST_F(ShortTakesGan, GapsLieInsideTheRealFrames) {
  const std::vector<Sequence> seqs = inpaint_sequences(short_takes(20), "train", "performance");
  const std::vector<Window> windows = make_padded_windows(seqs, kWindow, 0.5);
  const Batch b = make_batch(seqs, windows, kWindow);
  ASSERT_TRUE(b.valid.defined());
  Generator gen(3);
  for (int draw = 0; draw < 200; ++draw) {
    const Tensor mask = random_frame_mask(b, gen);
    for (std::int64_t i = 0; i < mask.numel(); ++i)
      if (b.valid.data<float>()[i] == 0.0f) {
        ASSERT_EQ(mask.data<float>()[i], 0.0f) << "draw " << draw << ", element " << i;
      }
  }
  // A mask that erases padding is refused rather than trained on.
  const Tensor all = Tensor::ones(b.valid.shape());
  EXPECT_NE(test::error_of([&] { make_inpaint_inputs(InpaintGuide::none, b, all, DistanceMap(), kInpaintFps, gen); })
                .find("inside the real frames"),
            std::string::npos);
}

// L_G, L_D and the gradients of L_G on G's weights, on batch `b` under `mask` (every draw
// from fixed seeds, both networks in evaluation mode so two calls compute the same).
struct Step {
  double g, d;
  std::vector<Tensor> grads;
};
Step step_on(InpaintGenerator& g, InpaintDiscriminator& d, const Batch& b, const Tensor& mask, const DistanceMap& distance_a) {
  Generator draws(11);
  const InpaintInputs in = make_inpaint_inputs(InpaintGuide::noisy, b, mask, DistanceMap(), kInpaintFps, draws);
  const Critic critic = [&](const Var& y) { return d.forward(y); };
  const InpaintLossWeights w;
  for (auto& [name, p] : g.named_parameters()) p.zero_grad();
  const GeneratorLoss gl = generator_loss(critic, inpaint_fill(g, in), b.clean, in.mask, distance_a, w, in.valid);
  backward(gl.total);
  Step s{gl.total.value().item(), 0, {}};
  for (auto& [name, p] : g.named_parameters()) s.grads.push_back(p.grad().value().clone());
  Generator t(12);
  s.d = discriminator_loss(critic, inpaint_fill(g, in).detach(), b.clean, in.mask, distance_a, w, t, in.valid).total.value().item();
  return s;
}

TEST_F(ShortTakesGan, WhatThePaddingHoldsChangesNoLossAndNoGradient) {
  const Dataset ds = short_takes(20);
  const std::vector<Sequence> seqs = inpaint_sequences(ds, "train", "performance");
  Batch b = make_batch(seqs, make_padded_windows(seqs, kWindow, 0.5), kWindow);
  const InpaintConfig config{.channels = ds.channels, .guide = InpaintGuide::noisy, .frames = kWindow, .hidden = 8};
  Generator init(5);
  InpaintGenerator g(config, init);
  InpaintDiscriminator d(config, init);
  g.eval();
  d.eval();
  Generator gen(6);
  const DistanceMap distance_a = DistanceMap::linear(Tensor::full({config.distances}, 0.7),
                                                     test::random_tensor({config.num_channels(), config.distances}, 6, -1.0, 1.0, Dtype::f32));
  const Tensor mask = random_frame_mask(b, gen);
  const Tensor valid = b.valid.clone();

  const Step held = step_on(g, d, b, mask, distance_a);  // make_batch's padding: the last frame held
  overwrite_padding(b, valid, 7.0f);
  const Step other = step_on(g, d, b, mask, distance_a);
  EXPECT_EQ(other.g, held.g);
  EXPECT_EQ(other.d, held.d);
  ASSERT_EQ(other.grads.size(), held.grads.size());
  for (std::size_t i = 0; i < held.grads.size(); ++i) EXPECT_EQ(max_abs_diff(other.grads[i], held.grads[i]), 0.0) << i;

  // Taken for real frames (no `valid`), the same change moves both losses: the check can fail.
  b.valid = Tensor();
  const Step as_real = step_on(g, d, b, mask, distance_a);
  overwrite_padding(b, valid, 0.0f);
  const Step as_real_changed = step_on(g, d, b, mask, distance_a);
  EXPECT_NE(as_real_changed.g, as_real.g);
  EXPECT_NE(as_real_changed.d, as_real.d);
}

}  // namespace
}  // namespace mograd
