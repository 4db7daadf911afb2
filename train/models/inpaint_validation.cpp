#include "train/models/inpaint_validation.h"

#include <algorithm>
#include <numeric>
#include <span>

#include "autograd/engine.h"
#include "tensor/error.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "train/data/motion_energy.h"
#include "train/eval/closure.h"
#include "train/models/inpaint_inputs.h"
#include "train/models/inpaint_training.h"
#include "train/models/inpaint_training_chunks.h"
#include "train/models/marginal_loss.h"
#include "train/models/masked_linear_base.h"

namespace mograd {
namespace {

double ratio(double fills, double truth) { return truth > 0 ? fills / truth : NAN; }

// Closure onsets on the erased frames of a batch: both eyes' summed, and the lips'.
struct ErasedClosures {
  double eyes = 0, lips = 0;
};

ErasedClosures erased_closures(const DistanceMap& closures, const Tensor& track, const Tensor& mask) {
  const std::int64_t B = track.shape()[0], T = track.shape()[1];
  const Tensor d = closures(track);  // [B, T, 3]
  const float* m = mask.data<float>();
  ErasedClosures out;
  for (std::int64_t i = 0; i < B; ++i) {
    const Tensor sample = slice(d, 0, i, i + 1).reshape({T, 3});
    const std::span<const float> erased(m + i * T, static_cast<std::size_t>(T));
    out.eyes += static_cast<double>(closure_onsets(sample, 0, kEyelidClosedCm, erased) +
                                    closure_onsets(sample, 1, kEyelidClosedCm, erased));
    out.lips += static_cast<double>(closure_onsets(sample, 2, kLipContactCm, erased));
  }
  return out;
}

// Each window's error summed over its erased frames (its channels' mean on each frame): the
// masked mean of the batch is their sum over the erased frames' count.
void add_window_errors(const Tensor& fill, const Tensor& truth, const Tensor& mask, bool squared,
                       std::vector<double>& out) {
  const std::int64_t B = truth.shape()[0], T = truth.shape()[1], C = truth.shape()[2];
  const float *y = fill.data<float>(), *x = truth.data<float>(), *m = mask.data<float>();
  for (std::int64_t i = 0; i < B; ++i) {
    double sum = 0;
    for (std::int64_t t = 0; t < T; ++t) {
      if (m[i * T + t] == 0) continue;
      for (std::int64_t c = 0; c < C; ++c) {
        const double e = double(y[(i * T + t) * C + c]) - x[(i * T + t) * C + c];
        sum += squared ? e * e : std::abs(e);
      }
    }
    out.push_back(sum / static_cast<double>(C));
  }
}

}  // namespace

InpaintValidation validate_fills(const InpaintValidationSet& set, const FillMethod& fill_of) {
  NoGradGuard no_grad;
  Generator gen(set.seed);
  InpaintValidation v;
  double count = 0, marginal = 0;
  MotionEnergy fill_energy, truth_energy;
  ErasedClosures fills, truth;
  const bool count_closures = set.closures.num_distances() == 3;
  for (std::span<const Window> w : batch_ranges(set.windows, 32)) {
    const Batch b = make_batch(set.sequences, w, set.frames);
    const Tensor mask = random_frame_mask(b, gen);
    const InpaintInputs in = make_inpaint_inputs(set.guide, b, mask, set.controls, kInpaintFps, gen);
    const double erased = sum_all(mask).item();
    const Var fill = fill_of(in);
    add_window_errors(fill.value(), b.clean, mask, set.squared, v.window_errors);
    marginal += marginal_loss(fill, b.clean, mask, set.loss_distances, in.valid).value().item() * erased;
    count += erased;
    fill_energy.add_erased(fill.value(), mask);
    truth_energy.add_erased(b.clean, mask);
    if (!count_closures) continue;
    const ErasedClosures f = erased_closures(set.closures, fill.value(), mask);
    const ErasedClosures t = erased_closures(set.closures, b.clean, mask);
    fills.eyes += f.eyes, fills.lips += f.lips, truth.eyes += t.eyes, truth.lips += t.lips;
  }
  v.erased_frames = count;
  v.error = count > 0 ? std::accumulate(v.window_errors.begin(), v.window_errors.end(), 0.0) / count : NAN;
  v.velocity_log_error = motion_ratio(fill_energy.velocity, truth_energy.velocity).log_error;
  v.marginal = count > 0 ? marginal / count : NAN;
  if (count_closures) {
    v.blinks = fills.eyes / 2, v.truth_blinks = truth.eyes / 2;
    v.lip_closures = fills.lips, v.truth_lip_closures = truth.lips;
  }
  return v;
}

double InpaintValidation::blink_ratio() const { return ratio(blinks, truth_blinks); }
double InpaintValidation::lip_closure_ratio() const { return ratio(lip_closures, truth_lip_closures); }

double InpaintValidation::closure_log_error() const {
  return (std::abs(std::log((blinks + 1) / (truth_blinks + 1))) +
          std::abs(std::log((lip_closures + 1) / (truth_lip_closures + 1)))) /
         2;
}

bool clearly_below(const InpaintValidation& v, const InpaintValidation& linear) {
  const std::size_t n = v.window_errors.size();
  if (n < 2 || linear.window_errors.size() != n) return v.error < linear.error;
  double mean = 0, squares = 0;
  for (std::size_t i = 0; i < n; ++i) mean += v.window_errors[i] - linear.window_errors[i];
  mean /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) squares += std::pow(v.window_errors[i] - linear.window_errors[i] - mean, 2);
  const double standard_error = std::sqrt(squares / static_cast<double>(n - 1) / static_cast<double>(n));
  return mean + 2 * standard_error < 0;
}

const char* inpaint_selection_name(InpaintSelection s) {
  switch (s) {
    case InpaintSelection::error: return "error";
    case InpaintSelection::error_and_velocity: return "error+velocity";
    case InpaintSelection::error_and_marginal: return "error+marginal";
    case InpaintSelection::lifelike: return "lifelike";
  }
  return "?";
}

InpaintSelection parse_inpaint_selection(const std::string& name) {
  for (const InpaintSelection s : {InpaintSelection::error, InpaintSelection::error_and_velocity,
                                   InpaintSelection::error_and_marginal, InpaintSelection::lifelike})
    if (name == inpaint_selection_name(s)) return s;
  fail("[train inpaint] unknown checkpoint selection '{}' (expected error, error+velocity, error+marginal or lifelike)",
       name);
}

double selection_score(InpaintSelection s, const InpaintValidation& v, const InpaintValidation& linear) {
  switch (s) {
    case InpaintSelection::error: return v.error;
    case InpaintSelection::error_and_velocity:
      return v.error / linear.error + v.velocity_log_error / linear.velocity_log_error;
    case InpaintSelection::error_and_marginal: return v.error / linear.error + v.marginal / linear.marginal;
    case InpaintSelection::lifelike: {
      if (!(v.error < linear.error)) return 2 + v.error / linear.error;
      // Where linear already closes as the truth does (a split without closures), there is
      // nothing for the closures to tell apart.
      const double closures = linear.closure_log_error() > 0 ? v.closure_log_error() / linear.closure_log_error() : 0;
      return v.velocity_log_error / linear.velocity_log_error + closures;
    }
  }
  return NAN;
}

DistanceMap closure_distances(const Rig& rig) {
  std::vector<std::int64_t> which;
  const std::vector<RigDistance>& defined = rig.distance_definitions();
  for (const char* name : {kEyelidGapDistances[0], kEyelidGapDistances[1], kLipGapDistance}) {
    const auto it = std::find_if(defined.begin(), defined.end(), [&](const RigDistance& d) { return d.name == name; });
    if (it == defined.end()) return DistanceMap();
    which.push_back(it - defined.begin());
  }
  return rig.distance_map(which);
}

InpaintValidation validate_fills(InpaintGenerator& generator, const InpaintValidationSet& set) {
  generator.eval();
  const InpaintValidation v = validate_fills(set, [&](const InpaintInputs& in) { return inpaint_fill(generator, in); });
  generator.train();
  return v;
}

InpaintValidation validate_linear_fills(const InpaintValidationSet& set) {
  return validate_fills(set, [](const InpaintInputs& in) { return Var(masked_linear_base(in.masked, in.mask)); });
}

}  // namespace mograd
