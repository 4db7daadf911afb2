// The chapter 6 inpainting GAN: its masks and guidance, the two networks' shapes, the
// losses term by term, and the WGAN-GP penalty's gradient through the spectrally
// normalised discriminator against finite differences.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/losses.h"
#include "tests/support/test_support.h"
#include "train/face/visemes.h"
#include "train/models/inpaint_gan.h"
#include "train/models/inpaint_inputs.h"
#include "train/models/inpaint_loss.h"
#include "train/models/masked_linear_base.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

TEST(InpaintMasks, SegmentsRangeFromOneFrameToTheWholeWindow) {
  Generator gen(1);
  constexpr std::int64_t B = 400, T = 200;
  const Tensor mask = random_frame_mask(B, T, gen);
  const float* m = mask.data<float>();
  std::int64_t whole = 0, short_ones = 0;
  for (std::int64_t b = 0; b < B; ++b) {
    std::int64_t erased = 0;
    for (std::int64_t t = 0; t < T; ++t) erased += m[b * T + t] == 1.0f;
    EXPECT_GE(erased, 1) << "sample " << b;
    whole += erased == T;
    short_ones += erased <= 20;
  }
  EXPECT_GT(whole, 0);
  EXPECT_GT(short_ones, B / 10);
}

TEST(InpaintMasks, KeyframesLieInsideErasedRunsAtMostEightTenthsOfASecondApart) {
  Generator gen(2);
  constexpr std::int64_t B = 100, T = 200;
  const double fps = 25;
  const Tensor mask = random_frame_mask(B, T, gen);
  const Tensor keys = random_keyframes(mask, fps, gen);
  const float *m = mask.data<float>(), *k = keys.data<float>();
  std::int64_t count = 0, max_gap = 0;
  for (std::int64_t b = 0; b < B; ++b) {
    std::int64_t last = -1;
    for (std::int64_t t = 0; t < T; ++t) {
      if (m[b * T + t] == 0.0f) {
        EXPECT_EQ(k[b * T + t], 0.0f);
        last = -1;
        continue;
      }
      if (k[b * T + t] == 1.0f) {
        ++count;
        if (last >= 0) max_gap = std::max(max_gap, t - last);
        last = t;
      }
    }
  }
  EXPECT_GT(count, 0);
  EXPECT_LE(max_gap, 1 + static_cast<std::int64_t>(0.8 * fps));
  EXPECT_GT(max_gap, 10);  // spacings do spread over the range
}

Batch toy_batch(std::int64_t B, std::int64_t T, std::int64_t N) {
  Batch b;
  b.clean = random_tensor({B, T, N}, 3, 0.1, 1.0, Dtype::f32);
  b.noisy = random_tensor({B, T, N}, 4, 0.1, 1.0, Dtype::f32);
  b.visemes = Tensor::full({B, T}, kVisemeMBP);
  return b;
}

TEST(InpaintInputs, GuidanceOnlyWhereTheAnimationIsErased) {
  constexpr std::int64_t B = 4, T = 30, N = 5;
  const Batch batch = toy_batch(B, T, N);
  Generator gen(5);
  const Tensor mask = random_frame_mask(B, T, gen);
  const DistanceMap controls = DistanceMap::linear(Tensor::full({8}, 2.0), random_tensor({N, 8}, 6, -1, 1, Dtype::f32));
  for (InpaintGuide g : {InpaintGuide::none, InpaintGuide::keyframes, InpaintGuide::noisy, InpaintGuide::visemes,
                         InpaintGuide::controls}) {
    InpaintConfig config{.channels = test::channel_names(N), .guide = g};
    const InpaintInputs in = make_inpaint_inputs(g, batch, mask, controls, 25, gen);
    const float *m = mask.data<float>(), *x = in.masked.data<float>();
    for (std::int64_t i = 0; i < B * T; ++i)
      for (std::int64_t c = 0; c < N; ++c)
        EXPECT_EQ(x[i * N + c], m[i] == 1.0f ? 0.0f : batch.clean.data<float>()[i * N + c]);
    if (g == InpaintGuide::none) {
      EXPECT_FALSE(in.constraint.defined());
      continue;
    }
    const std::int64_t F = config.guide_features();
    ASSERT_EQ(in.constraint.shape(), Shape({B, T, F})) << inpaint_guide_name(g);
    double inside = 0;
    for (std::int64_t i = 0; i < B * T; ++i)
      for (std::int64_t f = 0; f < F; ++f) {
        const float v = in.constraint.data<float>()[i * F + f];
        if (m[i] == 0.0f) {
          EXPECT_EQ(v, 0.0f) << inpaint_guide_name(g);
        }
        inside += std::abs(v);
      }
    EXPECT_GT(inside, 0.0) << inpaint_guide_name(g);
  }
  Batch no_noisy = batch;
  no_noisy.noisy = Tensor();
  EXPECT_NE(error_of([&] { make_inpaint_inputs(InpaintGuide::noisy, no_noisy, mask, {}, 25, gen); }).find("noisy track"),
            std::string::npos);
}

TEST(InpaintGan, ShapesAndTheirErrors) {
  InpaintConfig config{.channels = test::channel_names(34), .guide = InpaintGuide::visemes};
  EXPECT_EQ(config.critic_frames(), 13);  // 200 → 100 → 50 → 25 → 13
  EXPECT_EQ(config.generator_inputs(), 34 + 2 + kNumVisemes);
  Generator gen(7);
  InpaintGenerator g(config, gen);
  InpaintDiscriminator d(config, gen);
  constexpr std::int64_t B = 2, T = 200;
  const Var frame(Tensor::zeros({B, T, 1}));
  const Var fill = g.forward(Var(Tensor::zeros({B, T, 34})), frame, frame, Var(Tensor::zeros({B, T, kNumVisemes})));
  EXPECT_EQ(fill.shape(), Shape({B, T, 34}));
  EXPECT_EQ(d.forward(critic_input(fill, DistanceMap::linear(Tensor::zeros({6}), Tensor::zeros({34, 6})))).shape(), Shape({B, 1}));
  EXPECT_NE(error_of([&] { g.forward(Var(Tensor::zeros({B, T, 34})), frame, frame, Var()); }).find("visemes guidance"),
            std::string::npos);
  EXPECT_NE(error_of([&] { d.forward(Var(Tensor::zeros({B, 100, 40}))); }).find("expected Y [B, 200, 40]"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_inpaint_guide("audio"); }).find("unknown guidance 'audio'"), std::string::npos);
}

// One window of 6 frames, 2 channels: runs erased between kept frames, at the start and at
// the end; and a window erased whole.
TEST(InpaintFill, TheLinearBaseDrawsTheLineAcrossEachRunAndHoldsAtTheEdges) {
  const Tensor masked = Tensor::from({0, 0, 1, 10, 0, 0, 0, 0, 4, 40, 0, 0,  //
                                      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
                                     {2, 6, 2});
  const Tensor mask = Tensor::from({1, 0, 1, 1, 0, 1,  //
                                    1, 1, 1, 1, 1, 1},
                                   {2, 6, 1});
  const Tensor base = masked_linear_base(masked, mask);
  const std::vector<double> want{1, 10, 1, 10, 2, 20, 3, 30, 4, 40, 4, 40,  //
                                 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_FLOAT_EQ(base.data<float>()[i], want[i]) << i;
  EXPECT_NE(error_of([&] { masked_linear_base(masked, Tensor::zeros({2, 6, 2})); }).find("its mask [B, T, 1]"),
            std::string::npos);
}

// over-linear: an output layer of zeros fills as linear interpolation; the config keeps the
// form, and a file without it (before the option) reads as the thesis's whole fill.
TEST(InpaintFill, AnOverLinearGeneratorOfZerosFillsLinearlyAndTheConfigKeepsTheForm) {
  InpaintConfig config{.channels = test::channel_names(2), .fill = InpaintFill::over_linear};
  config.frames = 16;
  Generator gen(3);
  InpaintGenerator g(config, gen);
  g.eval();
  for (auto [name, p] : g.named_parameters())
    if (name.rfind("out.", 0) == 0) p.share_value(Tensor::zeros(p.shape()));
  Tensor masked = random_tensor({1, 16, 2}, 5, 0.0, 1.0, Dtype::f32), mask = Tensor::zeros({1, 16, 1});
  for (std::int64_t t = 4; t < 12; ++t) {
    mask.data<float>()[t] = 1;
    masked.data<float>()[2 * t] = masked.data<float>()[2 * t + 1] = 0;
  }
  const Tensor fill = g.forward(Var(masked), Var(mask), Var(random_tensor({1, 16, 1}, 6, -1.0, 1.0, Dtype::f32)), Var()).value();
  const Tensor want = masked_linear_base(masked, mask);
  for (std::int64_t i = 0; i < 32; ++i) EXPECT_FLOAT_EQ(fill.data<float>()[i], want.data<float>()[i]) << i;

  std::map<std::string, std::string> file;
  config.write_to(file);
  EXPECT_EQ(file.at("inpaint.fill"), "over-linear");
  EXPECT_EQ(InpaintConfig::read_from(file, "m.h5").fill, InpaintFill::over_linear);
  file.erase("inpaint.fill");
  EXPECT_EQ(InpaintConfig::read_from(file, "m.h5").fill, InpaintFill::whole);
  file["inpaint.fill"] = "cubic";
  EXPECT_NE(error_of([&] { InpaintConfig::read_from(file, "m.h5"); }).find("m.h5: config 'inpaint.fill'"), std::string::npos);
}

// linear-residual: the generator reads the straight line in place of the erased frames and
// adds its output to it. An output layer of zeros fills as linear interpolation; with the same
// weights as an over-linear generator (which reads zeros there) it fills differently, which
// it can only do by reading the line.
TEST(InpaintFill, ALinearResidualGeneratorReadsTheLineAndAddsToIt) {
  InpaintConfig config{.channels = test::channel_names(2), .fill = InpaintFill::linear_residual};
  config.frames = 16;
  Generator gen(3);
  InpaintGenerator g(config, gen);
  config.fill = InpaintFill::over_linear;
  Generator same(3);
  InpaintGenerator over(config, same);
  g.eval();
  over.eval();
  Tensor masked = random_tensor({1, 16, 2}, 5, 0.2, 1.0, Dtype::f32), mask = Tensor::zeros({1, 16, 1});
  for (std::int64_t t = 4; t < 12; ++t) {
    mask.data<float>()[t] = 1;
    masked.data<float>()[2 * t] = masked.data<float>()[2 * t + 1] = 0;
  }
  const Tensor noise = random_tensor({1, 16, 1}, 6, -1.0, 1.0, Dtype::f32);
  const auto fill_of = [&](InpaintGenerator& net) { return net.forward(Var(masked), Var(mask), Var(noise), Var()).value(); };
  const Tensor line = masked_linear_base(masked, mask);
  const Tensor trained = fill_of(g), zeros_in = fill_of(over);
  double apart = 0;
  for (std::int64_t i = 8; i < 24; ++i) apart += std::abs(trained.data<float>()[i] - zeros_in.data<float>()[i]);
  EXPECT_GT(apart, 1e-3);

  for (auto [name, p] : g.named_parameters())
    if (name.rfind("out.", 0) == 0) p.share_value(Tensor::zeros(p.shape()));
  const Tensor fill = fill_of(g);
  for (std::int64_t i = 0; i < 32; ++i) EXPECT_FLOAT_EQ(fill.data<float>()[i], line.data<float>()[i]) << i;

  std::map<std::string, std::string> file;
  config.fill = InpaintFill::linear_residual;
  config.write_to(file);
  EXPECT_EQ(file.at("inpaint.fill"), "linear-residual");
  EXPECT_EQ(InpaintConfig::read_from(file, "m.h5").fill, InpaintFill::linear_residual);
}

// The variety form: per window, L_feat of the fill nearest the truth; the critic's term and
// L_dis averaged over the fills; one fill is generator_loss itself.
TEST(InpaintLoss, VarietyTakesEachWindowsNearestFill) {
  constexpr std::int64_t B = 2, T = 3, N = 2;
  const Tensor truth = Tensor::zeros({B, T, N}, Dtype::f64), mask = Tensor::full({B, T, 1}, 1.0, Dtype::f64);
  const DistanceMap a = DistanceMap::linear(Tensor::full({6}, 0.5), random_tensor({N, 6}, 9));
  // Fill A is near the truth in window 0 (0.1) and far in window 1 (0.5); fill B the reverse.
  Tensor va = Tensor::full({B, T, N}, 0.1, Dtype::f64), vb = Tensor::full({B, T, N}, 0.5, Dtype::f64);
  for (std::int64_t i = T * N; i < B * T * N; ++i) {
    va.data<double>()[i] = 0.5;
    vb.data<double>()[i] = 0.2;
  }
  Var fa(va, true), fb(vb, true);
  const Critic score = [](const Var& y) { return sum(y, {1, 2}); };
  InpaintLossWeights w;
  w.feat_squared = true;
  const GeneratorLoss one = generator_loss(score, fa, truth, mask, a, w);
  const GeneratorLoss same = generator_loss_of_draws(score, {fa}, truth, mask, a, w);
  EXPECT_DOUBLE_EQ(same.total.value().item(), one.total.value().item());

  const GeneratorLoss both = generator_loss_of_draws(score, {fa, fb}, truth, mask, a, w);
  const GeneratorLoss lb = generator_loss(score, fb, truth, mask, a, w);
  EXPECT_NEAR(both.feat, 10.0 * (0.1 * 0.1 + 0.2 * 0.2) / 2, 1e-12);  // α_gt = 10 on the erased frames
  EXPECT_NEAR(both.adversarial, (one.adversarial + lb.adversarial) / 2, 1e-12);
  EXPECT_NEAR(both.dis, (one.dis + lb.dis) / 2, 1e-12);
  // L_feat's gradient reaches each window's nearest fill only.
  w.adversarial = w.dis = 0;
  backward(generator_loss_of_draws(score, {fa, fb}, truth, mask, a, w).total);
  const Tensor ga = fa.grad().value(), gb = fb.grad().value();
  for (std::int64_t i = 0; i < T * N; ++i) {
    EXPECT_GT(ga.data<double>()[i], 0.0) << i;
    EXPECT_EQ(gb.data<double>()[i], 0.0) << i;
    EXPECT_EQ(ga.data<double>()[T * N + i], 0.0) << i;
    EXPECT_GT(gb.data<double>()[T * N + i], 0.0) << i;
  }
}

// A critic whose score is Σ w ⊙ Y: its gradient with respect to Y is w everywhere.
Critic linear_critic(const Tensor& w) {
  return [w](const Var& y) { return sum(y * expand(Var(w), y.shape()), {1, 2}); };
}

TEST(InpaintLoss, TermsAsTheThesisWritesThem) {
  constexpr std::int64_t B = 2, T = 4, N = 2;
  const Tensor truth = random_tensor({B, T, N}, 8);
  const Tensor mask = Tensor::from({0, 1, 1, 0, 1, 1, 1, 1}, {B, T, 1}, Dtype::f64);
  const DistanceMap a = DistanceMap::linear(Tensor::full({6}, 0.5), random_tensor({N, 6}, 9));  // d = 0.5 + x · a
  Var fill(random_tensor({B, T, N}, 10), true);
  const Critic two = [](const Var& y) { return sum(y, {1, 2}) * 0.0 + 2.0; };
  InpaintLossWeights w;
  const GeneratorLoss gl = generator_loss(two, fill, truth, mask, a, w);
  double feat = 0, dis = 0;
  const std::vector<double> f = fill.value().to_vector(), x = truth.to_vector(), m = mask.to_vector(),
                            av = a.basis().to_vector();
  for (std::int64_t i = 0; i < B * T; ++i) {
    for (std::int64_t c = 0; c < N; ++c) feat += (m[i] == 1 ? 10.0 : 1.0) * std::abs(f[i * N + c] - x[i * N + c]);
    for (std::int64_t k = 0; k < 6; ++k) {
      double d = 0;
      for (std::int64_t c = 0; c < N; ++c) d += (f[i * N + c] - x[i * N + c]) * av[c * 6 + k];
      dis += d * d;
    }
  }
  EXPECT_NEAR(gl.adversarial, 1.0 - 2.0, 1e-12);
  EXPECT_NEAR(gl.feat, feat / (B * T * N), 1e-12);
  EXPECT_NEAR(gl.dis, dis / (B * T * 6), 1e-12);
  EXPECT_NEAR(gl.total.value().item(), 0.05 * gl.adversarial + gl.feat + gl.dis, 1e-12);
  // The thesis's weighting: α_gt on the kept frames, the adversarial term unweighted.
  InpaintLossWeights thesis;
  thesis.alpha_on_kept = true;
  thesis.adversarial = 1;
  const GeneratorLoss tl = generator_loss(two, fill, truth, mask, a, thesis);
  double kept_feat = 0;
  for (std::int64_t i = 0; i < B * T; ++i)
    for (std::int64_t c = 0; c < N; ++c) kept_feat += (m[i] == 1 ? 1.0 : 10.0) * std::abs(f[i * N + c] - x[i * N + c]);
  EXPECT_NEAR(tl.feat, kept_feat / (B * T * N), 1e-12);
  EXPECT_NEAR(tl.total.value().item(), tl.adversarial + tl.feat + tl.dis, 1e-12);
  // Squared errors (mograd's default in `train inpaint`): the same weighting of (G − X_gt)².
  InpaintLossWeights squared;
  squared.feat_squared = true;
  double squared_feat = 0;
  for (std::int64_t i = 0; i < B * T; ++i)
    for (std::int64_t c = 0; c < N; ++c)
      squared_feat += (m[i] == 1 ? 10.0 : 1.0) * (f[i * N + c] - x[i * N + c]) * (f[i * N + c] - x[i * N + c]);
  EXPECT_NEAR(generator_loss(two, fill, truth, mask, a, squared).feat, squared_feat / (B * T * N), 1e-12);

  // L_D: with D ≡ 2 the WGAN form gives (1 − 2) + (1 + 2), the hinge clips the first at 0.
  Generator gen(11);
  w.form = AdversarialForm::wgan;
  const DiscriminatorLoss wgan = discriminator_loss(two, fill, truth, mask, a, w, gen);
  EXPECT_NEAR(wgan.real, -1.0, 1e-12);
  EXPECT_NEAR(wgan.fake, 3.0, 1e-12);
  w.form = AdversarialForm::hinge;
  const DiscriminatorLoss hinge = discriminator_loss(two, fill, truth, mask, a, w, gen);
  EXPECT_NEAR(hinge.real, 0.0, 1e-12);
  EXPECT_NEAR(hinge.fake, 3.0, 1e-12);

  // L_gp with a linear critic: ∇_U D = w, so each sample's norm is ‖w ⊙ M_b‖.
  const Tensor cw = random_tensor({1, T, N + 6}, 12);
  const DiscriminatorLoss lin = discriminator_loss(linear_critic(cw), fill, truth, mask, a, w, gen);
  double want = 0;
  const std::vector<double> c = cw.to_vector();
  for (std::int64_t b = 0; b < B; ++b) {
    double sq = 0;
    for (std::int64_t t = 0; t < T; ++t)
      for (std::int64_t k = 0; k < N + 6; ++k) sq += m[b * T + t] * c[t * (N + 6) + k] * c[t * (N + 6) + k];
    want += (std::sqrt(sq) - 1) * (std::sqrt(sq) - 1) / B;
  }
  EXPECT_NEAR(lin.gp, want, 1e-9);
  EXPECT_NEAR(lin.total.value().item(), lin.real + lin.fake + 10 * lin.gp, 1e-9);
}

// The must-hold of issue 7: ∂L_gp/∂θ, a derivative of ∇_U D, equals finite differences of
// L_gp itself over every weight of a small float64 discriminator with the model's structure
// (four spectrally normalised stride-2 convolutions, LeakyReLU, linear score).
TEST(InpaintLoss, PenaltyGradientThroughTheSpectralNormCriticMatchesFiniteDifferences) {
  InpaintConfig config{.channels = test::channel_names(3), .frames = 16, .critic_channels = {4, 3, 3, 2}, .dtype = Dtype::f64};
  Generator gen(13);
  InpaintDiscriminator d(config, gen);
  {
    // Power iterations in training mode, then frozen (eval): every evaluation below must
    // see the same function of the weights.
    NoGradGuard no_grad;
    for (int i = 0; i < 20; ++i) d.forward(Var(random_tensor({1, 16, 9}, 100 + i)));
  }
  d.eval();
  constexpr std::int64_t B = 3;
  const Tensor u = random_tensor({B, 16, 9}, 14, -2, 2);
  Tensor mask = Tensor::zeros({B, 16, 1}, Dtype::f64);
  for (std::int64_t i = 0; i < B * 16; ++i) mask.data<double>()[i] = (i % 16) >= 4 + 3 * (i / 16);  // a gap per sample
  const Critic critic = [&](const Var& y) { return d.forward(y); };
  auto penalty = [&] { return gradient_penalty(critic, Var(u), mask); };

  d.zero_grad();
  backward(penalty());
  constexpr double eps = 1e-6;
  double max_err = 0, max_grad = 0;
  std::int64_t checked = 0;
  for (auto& [name, p] : d.named_parameters()) {
    Tensor value = p.value();
    double* w = value.data<double>();
    // The score's bias does not enter ∇_U D, so the penalty leaves it without a gradient.
    const std::vector<double> analytical =
        p.grad().defined() ? p.grad().value().to_vector() : std::vector<double>(value.numel(), 0.0);
    for (std::int64_t i = 0; i < value.numel(); ++i) {
      const double keep = w[i];
      w[i] = keep + eps;
      const double plus = penalty().value().item();
      w[i] = keep - eps;
      const double minus = penalty().value().item();
      w[i] = keep;
      const double numerical = (plus - minus) / (2 * eps);
      max_err = std::max(max_err, std::abs(numerical - analytical[i]) / std::max(1.0, std::abs(numerical)));
      max_grad = std::max(max_grad, std::abs(analytical[i]));
      ++checked;
    }
  }
  EXPECT_EQ(checked, d.parameter_count());
  EXPECT_LT(max_err, 1e-6);
  EXPECT_GT(max_grad, 1e-3);  // the penalty does reach the weights
}

}  // namespace
}  // namespace mograd
