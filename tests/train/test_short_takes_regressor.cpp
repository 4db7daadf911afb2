// Takes shorter than ch. 5's 64-frame window are padded, not refused (issue 20 item 6): a
// corpus of short takes trains both architectures; the padding is the last frame held and
// its targets change no loss; evaluation scores a short take's real frames only.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "autograd/engine.h"
#include "tests/support/synthetic_corpus.h"
#include "tests/support/test_support.h"
#include "tensor/ops_elementwise.h"
#include "train/face/rig.h"
#include "train/eval/editing_eval.h"
#include "train/models/regressor_training.h"
#include "train/models/regressor_windows.h"

namespace mograd {
namespace {

// Performance takes of 30 to 45 frames: all shorter than the 64-frame window.
Dataset short_takes() {
  return test::simulated_corpus(3, 4, [&](int s, int k, synth::SequenceSpec& spec) {
    spec.id = fmt::format("s{}_{}", s, k);
    spec.subject = fmt::format("s{}", s);
    spec.split = s == 2 ? "test" : "train";
    spec.group = "performance";
    spec.sentences = 0;
    spec.frames = 30 + 5 * k;
    spec.noisy = false;
  });
}

class ShortTakesRegressor : public test::TempDirTest {};

TEST_F(ShortTakesRegressor, BothArchitecturesTrainAndEvaluationScoresTheRealFramesOnly) {
  const Dataset ds = short_takes();
  for (EditingArchitecture system : {EditingArchitecture::ours, EditingArchitecture::holden}) {
    RegressorTrainOptions o;
    o.architecture.system = system;
    o.architecture.widths = {8, 16};
    o.group = "performance";
    o.batch = 4;
    o.epochs = 2;
    o.heldout = test_subjects(ds, o.group);
    o.out = path(system == EditingArchitecture::ours ? "ours.h5" : "holden.h5");
    o.quiet = true;
    const auto model = train_editing_system(ds, o);

    const std::vector<Sequence> unseen = with_subjects(group_sequences(ds, o.group), o.heldout, true);
    const EditingReport r = evaluate_editing({model.get()}, unseen);
    std::int64_t frames = 0;
    for (const Sequence& s : unseen) frames += s.frames();
    EXPECT_EQ(r.frames, frames);
    // The report's MSE is the per-take animation against the take's own frames, nothing more.
    const EditingMethod m = model->methods().front();
    double sse = 0;
    for (const Sequence& s : unseen) {
      const Tensor animation = model->animate(model->layout().measure(s.clean), m);
      ASSERT_EQ(animation.shape()[0], s.frames());
      for (const GroupLayout& g : model->layout().groups)
        for (std::int64_t t = 0; t < s.frames(); ++t)
          for (std::int64_t c : g.channels) {
            const double d = animation.data<float>()[t * animation.shape()[1] + c] - s.clean.data<float>()[t * s.clean.shape()[1] + c];
            sse += d * d;
          }
    }
    double pooled_sse = 0;
    for (std::size_t g = 0; g < model->layout().groups.size(); ++g) pooled_sse += r.methods.at(m).sse.at(g);
    EXPECT_NEAR(pooled_sse, sse, 1e-6 * sse) << editing_method_name(m);
  }
}

TEST_F(ShortTakesRegressor, ShortTakesAreOneWindowEachPaddedAndTheirPaddingChangesNoLoss) {
  const Dataset ds = short_takes();
  const std::vector<Sequence> seqs = group_sequences(ds, "performance");
  const EditingLayout layout = make_editing_layout(Rig::from_data(*ds.rig, ds.channels), seqs);
  const GroupLayout& g = layout.groups.front();
  const GroupWindows w = cut_group_windows(layout, g, seqs, 64, 0.75);
  ASSERT_EQ(w.size(), static_cast<std::int64_t>(seqs.size()));
  ASSERT_TRUE(w.valid.defined());
  const std::int64_t K = w.targets.size(2);
  for (std::int64_t i = 0; i < w.size(); ++i) {
    const std::int64_t real = seqs[static_cast<std::size_t>(i)].frames();
    const float* v = w.valid.data<float>() + i * 64;
    const float* y = w.targets.data<float>() + i * 64 * K;
    for (std::int64_t t = 0; t < 64; ++t) {
      EXPECT_EQ(v[t], t < real ? 1.0f : 0.0f);
      if (t >= real) {
        for (std::int64_t k = 0; k < K; ++k) ASSERT_EQ(y[t * K + k], y[(real - 1) * K + k]) << "window " << i << " frame " << t;
      }
    }
  }

  // The loss and its gradient ignore the padded targets, and at Holden's code rate (T / 2) too;
  // the same change counted as real frames moves the loss, so the check can fail.
  Tensor other = w.targets.clone();
  for (std::int64_t i = 0; i < other.numel(); ++i)
    if (w.valid.data<float>()[i / K] == 0.0f) other.data<float>()[i] = 5.0f;
  Var prediction(Tensor::zeros(w.targets.shape()), true);
  auto loss_and_grad = [&](const Tensor& targets, const Tensor& valid) {
    prediction.zero_grad();
    const Var l = window_mse(prediction, Var(targets), valid);
    backward(l);
    return std::pair{l.item(), prediction.grad().value().clone()};
  };
  const auto [loss, grad] = loss_and_grad(w.targets, w.valid);
  const auto [other_loss, other_grad] = loss_and_grad(other, w.valid);
  EXPECT_EQ(other_loss, loss);
  EXPECT_EQ(max_abs_diff(other_grad, grad), 0.0);
  EXPECT_NE(loss_and_grad(other, Tensor()).first, loss_and_grad(w.targets, Tensor()).first);

  const Tensor code = Tensor::zeros({w.size(), 32, K});
  Tensor code_target = Tensor::ones({w.size(), 32, K});
  const double code_loss = window_mse(Var(code), Var(code_target), w.valid).item();
  for (std::int64_t i = 0; i < code_target.numel(); ++i)  // code frame j pools frames 2j, 2j + 1
    if (w.valid.data<float>()[(i / (32 * K)) * 64 + 2 * ((i / K) % 32)] == 0.0f) code_target.data<float>()[i] = 9.0f;
  EXPECT_EQ(window_mse(Var(code), Var(code_target), w.valid).item(), code_loss);
}

}  // namespace
}  // namespace mograd
