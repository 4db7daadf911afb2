#include "train/cli/inpaint_whole_takes.h"

#include <algorithm>
#include <fmt/format.h>

#include "autograd/engine.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "train/cli/result_table.h"
#include "train/data/windows.h"
#include "train/eval/cleaner_eval.h"
#include "train/eval/mean_pose.h"
#include "train/models/inpaint_training.h"

namespace mograd {
namespace {

// Σ (y − x)² over every element of two [T, C] tracks.
double squared_error(const Tensor& x, const Tensor& y) {
  if (x.shape() != y.shape()) fail("[eval inpaint] whole takes: tracks of shapes {} and {}", x.shape().str(), y.shape().str());
  const float* a = x.data<float>();
  const float* b = y.data<float>();
  double sse = 0.0;
  for (std::int64_t i = 0; i < x.numel(); ++i) sse += (double(b[i]) - a[i]) * (double(b[i]) - a[i]);
  return sse;
}

}  // namespace

InpaintInputs whole_sequence_inputs(InpaintGuide guide, const Sequence& s, FrameGap erased, const DistanceMap& controls,
                                    Generator& gen) {
  const std::int64_t T = s.frames();
  const Batch b = make_batch({s}, std::vector<Window>{{0, 0}}, T);
  Tensor mask = Tensor::zeros({1, T, 1});
  for (std::int64_t t = erased.begin; t < erased.end; ++t) mask.data<float>()[t] = 1.0f;
  return make_inpaint_inputs(guide, b, mask, controls, kInpaintFps, gen);
}

Tensor cleaned_at_inpaint_rate(Cleaner& cleaner, const Sequence& native) {
  Sequence out = native;
  out.clean = cleaner_method(cleaner, true)(native);
  return at_inpaint_rate(out).clean;
}

WholeTakeScores score_whole_takes(InpaintGenerator& generator, InpaintGuide guide, const std::vector<Sequence>& native,
                                  const std::vector<Sequence>& at_25, Cleaner* cleaner, const DistanceMap& controls,
                                  Generator& gen) {
  if (native.size() != at_25.size()) fail("[eval inpaint] whole takes: {} takes and {} resampled", native.size(), at_25.size());
  WholeTakeScores s;
  if (at_25.empty()) return s;
  const Tensor pose = mean_pose(at_25);
  double gan = 0, cleaned = 0, noisy = 0, mean = 0, values = 0;
  NoGradGuard no_grad;
  for (std::size_t i = 0; i < at_25.size(); ++i) {
    const Sequence& take = at_25[i];
    if (!take.noisy.defined()) fail("[eval inpaint] whole takes: test take '{}' has no noisy track", take.id);
    const std::int64_t T = take.frames(), C = take.clean.shape()[1];
    const InpaintInputs in = whole_sequence_inputs(guide, take, {0, T}, controls, gen);
    const Tensor fill = generator.forward(Var(in.masked), Var(in.mask), Var(in.noise),
                                          in.constraint.defined() ? Var(in.constraint) : Var())
                            .value()
                            .reshape({T, C});
    gan += squared_error(take.clean, clamp(fill, 0.0, 1.0));
    noisy += squared_error(take.clean, take.noisy);
    mean += squared_error(take.clean, held_pose(pose, T));
    if (cleaner) cleaned += squared_error(take.clean, cleaned_at_inpaint_rate(*cleaner, native[i]));
    values += static_cast<double>(T * C);
    ++s.takes;
    s.frames += T;
  }
  if (values == 0) return s;
  s.gan = gan / values;
  s.noisy = noisy / values;
  s.mean_pose = mean / values;
  if (cleaner) s.cleaner = cleaned / values;
  return s;
}

void print_whole_take_table(const WholeTakeScores& s, InpaintGuide guide, bool json) {
  ResultTable t("whole_takes",
                fmt::format("Whole takes erased and regenerated from the noisy track (§6.3.3.2): MSE over {} test takes, {} "
                            "frames at 25 fps",
                            s.takes, s.frames),
                {{"method", ""}, {"", "method", -32}, {"thesis_mse", "thesis", 7, 3}, {"mse", "MSE"}});
  t.add({fmt::format("gan_{}", inpaint_guide_name(guide)), fmt::format("GAN ({} guidance)", inpaint_guide_name(guide)),
         0.013, s.gan});
  t.add({"cleaner_clip", "Ch. 4 cleaner + Clip", 0.012, s.cleaner});
  t.add({"noisy", "Noisy track (raw)", NAN, s.noisy});
  t.add({"mean_pose", "Mean pose (mograd's)", NAN, s.mean_pose});
  t.print(json);
}

}  // namespace mograd
