#include "train/eval/inpaint_eval.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "autograd/engine.h"
#include "tensor/error.h"
#include "train/eval/closure.h"
#include "train/face/visemes.h"
#include "train/models/inpaint_inputs.h"

namespace mograd {

std::vector<GapCase> place_gaps(const std::vector<Sequence>& sequences, std::int64_t frames, std::int64_t gap_frames,
                                std::uint64_t seed, std::int64_t per_window) {
  // Two kept frames either side: the cubic baseline's boundary slopes read them.
  const std::int64_t starts = frames - gap_frames - 3;
  if (gap_frames < 1 || starts < 1)
    fail("[eval inpaint] a {}-frame gap does not fit a {}-frame window with two kept frames either side", gap_frames,
         frames);
  if (per_window < 1) fail("[eval inpaint] {} gaps per window: expected at least 1", per_window);
  Generator gen(seed);
  std::vector<GapCase> cases;
  for (const Window& w : make_padded_windows(sequences, frames, 0.0)) {
    const std::int64_t fitting = real_frames(sequences, w, frames) - gap_frames - 3;
    if (fitting < 1) continue;
    for (std::int64_t k = 0; k < per_window; ++k) {
      const std::int64_t begin = 2 + static_cast<std::int64_t>(gen.below(static_cast<std::uint64_t>(fitting)));
      cases.push_back({w, {begin, begin + gap_frames}});
    }
  }
  return cases;
}

Tensor window_truth(const std::vector<Sequence>& sequences, const GapCase& c, std::int64_t frames) {
  const std::int64_t C = sequences[c.window.sequence].clean.shape()[1];
  return make_batch(sequences, std::span(&c.window, 1), frames).clean.reshape({frames, C});
}

double GapScore::bilabial_share() const {
  return bilabials > 0 ? static_cast<double>(bilabials_closed) / static_cast<double>(bilabials) : NAN;
}

GapScore score_gap_fills(const std::vector<Sequence>& sequences, const std::vector<GapCase>& cases,
                         const std::vector<Tensor>& fills, std::int64_t frames, const Rig* rig, double fps) {
  if (fills.size() != cases.size()) fail("[eval inpaint] {} fills for {} gaps", fills.size(), cases.size());
  GapScore s;
  MotionEnergy fill_energy, truth_energy;
  double squared = 0, values = 0, gap_frames = 0;
  std::int64_t eye_onsets = 0, lip_onsets = 0;
  std::vector<std::int64_t> eyes;
  std::int64_t lip = -1;
  if (rig) {
    for (const char* name : kEyelidGapDistances) eyes.push_back(rig->distance_index(name));
    lip = rig->distance_index(kLipGapDistance);
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const GapCase& c = cases[i];
    const Tensor truth = window_truth(sequences, c, frames);
    const Tensor& fill = fills[i];
    if (fill.shape() != truth.shape() || fill.dtype() != Dtype::f32)
      fail("[eval inpaint] fill {} is not a [{}, {}] float32 track", i, frames, truth.shape()[1]);
    const std::int64_t C = truth.shape()[1];
    const float *x = truth.data<float>(), *y = fill.data<float>();
    for (std::int64_t k = c.gap.begin * C; k < c.gap.end * C; ++k) squared += std::pow(double(y[k]) - x[k], 2);
    values += static_cast<double>(c.gap.frames() * C);
    gap_frames += static_cast<double>(c.gap.frames());
    fill_energy.add(fill, c.gap);
    truth_energy.add(truth, c.gap);
    if (!rig) continue;
    const Tensor d = rig->distances(fill);
    std::vector<float> in_gap(static_cast<std::size_t>(frames), 0.0f);
    std::fill(in_gap.begin() + c.gap.begin, in_gap.begin() + c.gap.end, 1.0f);
    for (std::int64_t e : eyes) eye_onsets += closure_onsets(d, e, kEyelidClosedCm, in_gap);
    lip_onsets += closure_onsets(d, lip, kLipContactCm, in_gap);
    const std::vector<std::int8_t>& visemes = sequences[c.window.sequence].visemes;
    if (visemes.empty()) continue;
    const std::int64_t D = d.shape()[1];
    const float* dist = d.data<float>();
    auto bilabial = [&](std::int64_t t) { return visemes[c.window.start + t] == kVisemeMBP; };
    for (std::int64_t t = c.gap.begin; t < c.gap.end;) {
      if (!bilabial(t)) { ++t; continue; }
      bool closed = false;
      for (; t < c.gap.end && bilabial(t); ++t) closed |= dist[t * D + lip] < kLipContactCm;
      ++s.bilabials;
      s.bilabials_closed += closed;
    }
  }
  s.mse = values > 0 ? squared / values : NAN;
  s.velocity = motion_ratio(fill_energy.velocity, truth_energy.velocity);
  s.acceleration = motion_ratio(fill_energy.acceleration, truth_energy.acceleration);
  const double minutes = gap_frames / fps / 60.0;
  s.blinks_per_minute = rig ? eye_onsets / 2.0 / minutes : NAN;
  s.lip_closures_per_minute = rig ? lip_onsets / minutes : NAN;
  return s;
}

std::vector<Tensor> generator_gap_fills(InpaintGenerator& generator, InpaintGuide guide,
                                        const std::vector<Sequence>& sequences, const std::vector<GapCase>& cases,
                                        std::int64_t frames, const DistanceMap& controls, Generator& gen) {
  NoGradGuard no_grad;
  generator.eval();
  std::vector<Window> windows;
  for (const GapCase& c : cases) windows.push_back(c.window);
  std::vector<Tensor> fills;
  for (std::span<const Window> w : batch_ranges(windows, 32)) {
    const Batch b = make_batch(sequences, w, frames);
    const std::int64_t B = b.clean.shape()[0], C = b.clean.shape()[2], first = static_cast<std::int64_t>(fills.size());
    Tensor mask = Tensor::zeros({B, frames, 1});
    for (std::int64_t i = 0; i < B; ++i) {
      const FrameGap gap = cases[first + i].gap;
      for (std::int64_t t = gap.begin; t < gap.end; ++t) mask.data<float>()[i * frames + t] = 1.0f;
    }
    const InpaintInputs in = make_inpaint_inputs(guide, b, mask, controls, kInpaintFps, gen);
    const Tensor out = generator
                           .forward(Var(in.masked), Var(in.mask), Var(in.noise),
                                    in.constraint.defined() ? Var(in.constraint) : Var())
                           .value();
    const float* g = out.data<float>();
    for (std::int64_t i = 0; i < B; ++i) {
      Tensor fill = window_truth(sequences, cases[first + i], frames);
      const FrameGap gap = cases[first + i].gap;
      float* y = fill.data<float>();
      for (std::int64_t k = gap.begin * C; k < gap.end * C; ++k) y[k] = g[i * frames * C + k];
      fills.push_back(std::move(fill));
    }
  }
  return fills;
}

std::vector<Tensor> real_detail_gap_fills(const std::vector<Sequence>& donors, const std::vector<GapCase>& cases,
                                          const std::vector<Tensor>& truth, std::uint64_t seed) {
  if (truth.size() != cases.size()) fail("real_detail_gap_fills: {} cases, but {} windows", cases.size(), truth.size());
  Generator gen(seed);
  std::vector<Tensor> fills;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const FrameGap gap = cases[i].gap;
    // A stretch starts at 1 ..= T - frames - 1 of a T-frame donor.
    auto starts = [&](const Sequence& s) { return std::max<std::int64_t>(0, s.frames() - gap.frames() - 1); };
    std::uint64_t total = 0;
    for (const Sequence& s : donors) total += static_cast<std::uint64_t>(starts(s));
    if (total == 0) return {};
    std::uint64_t pick = gen.below(total);
    for (const Sequence& s : donors) {
      const auto n = static_cast<std::uint64_t>(starts(s));
      if (pick >= n) { pick -= n; continue; }
      const std::int64_t begin = 1 + static_cast<std::int64_t>(pick);
      fills.push_back(real_detail_gap_fill(truth[i], gap, s.clean, {begin, begin + gap.frames()}));
      break;
    }
  }
  return fills;
}

double mean_gap_difference(const std::vector<GapCase>& cases, const std::vector<Tensor>& a, const std::vector<Tensor>& b) {
  if (a.size() != cases.size() || b.size() != cases.size())
    fail("mean_gap_difference: {} cases, but {} and {} fills", cases.size(), a.size(), b.size());
  double sum = 0;
  std::int64_t n = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::int64_t C = a[i].shape()[1];
    const float* x = a[i].data<float>();
    const float* y = b[i].data<float>();
    for (std::int64_t k = cases[i].gap.begin * C; k < cases[i].gap.end * C; ++k) sum += std::abs(x[k] - y[k]);
    n += (cases[i].gap.end - cases[i].gap.begin) * C;
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace mograd
