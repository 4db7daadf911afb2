#include "train/eval/cleaner_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "tensor/ops_elementwise.h"
#include "train/data/windows.h"

namespace mograd {
namespace {

struct ErrorSums {
  double se = 0, ae = 0, n = 0;
  void add(const Tensor& a, const Tensor& b) {
    check_same_shape(a, b, "cleaner eval");
    const float* x = a.data<float>();
    const float* y = b.data<float>();
    for (std::int64_t i = 0; i < a.numel(); ++i) {
      const double e = static_cast<double>(x[i]) - y[i];
      se += e * e;
      ae += std::abs(e);
    }
    n += static_cast<double>(a.numel());
  }
  double mse() const { return n > 0 ? se / n : NAN; }
  double mae() const { return n > 0 ? ae / n : NAN; }
};

}  // namespace

std::function<Tensor(const Sequence&)> cleaner_method(Cleaner& model, bool clip, WeightFormat format) {
  return [&model, clip, format](const Sequence& s) {
    const Tensor out = model.clean(s.noisy, frame_deltas(s), format);
    return clip ? clamp(out, 0.0, 1.0) : out;
  };
}

std::vector<MethodScore> score_methods(const std::vector<Sequence>& sequences, const std::vector<CleanerMethod>& methods,
                                       const Rig* rig) {
  std::vector<std::int64_t> eyelids;
  if (rig)
    for (const char* name : kEyelidGapDistances)
      for (std::int64_t d = 0; d < rig->num_distances(); ++d)
        if (rig->distance_definitions()[d].name == name) eyelids.push_back(d);
  std::vector<MethodScore> scores;
  for (const CleanerMethod& m : methods) {
    MethodScore score;
    score.method = &m;
    ErrorSums sums;
    for (const Sequence& s : sequences) {
      const auto start = std::chrono::steady_clock::now();
      const Tensor out = m.run(s);
      score.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      sums.add(out, s.clean);
      if (eyelids.empty()) continue;
      const Tensor truth = rig->distances(s.clean), mine = rig->distances(out);
      for (std::int64_t d : eyelids) score.blinks.add(count_closures(truth, mine, d, kEyelidClosedCm));
    }
    score.mse = sums.mse();
    score.mae = sums.mae();
    scores.push_back(score);
  }
  return scores;
}

std::vector<RateScore> score_frame_rates(Cleaner& model, const std::vector<Sequence>& sequences,
                                         const std::vector<double>& rates) {
  double top = 0;
  for (const Sequence& s : sequences) top = std::max(top, s.fps);
  std::vector<RateScore> out;
  for (double fps : rates) {
    ErrorSums ours, raw;
    for (const Sequence& s : sequences) {
      if (s.fps != top) continue;
      const Sequence r = resample(s, fps);
      if (r.frames() < 2) continue;
      ours.add(model.clean(r.noisy, frame_deltas(r)), r.clean);
      raw.add(r.noisy, r.clean);
    }
    out.push_back({fps, ours.mse(), raw.mse(), static_cast<std::int64_t>(ours.n / std::max<double>(1, model.config().num_channels()))});
  }
  return out;
}

DriftScore measure_drift(Cleaner& model, const Sequence& s, double window_s) {
  const std::int64_t T = s.frames();
  const std::int64_t w = std::llround(window_s * s.fps);
  if (T < 2 * w) fail("[drift] sequence {} has {} frames, fewer than two {} s windows", s.id, T, window_s);
  const Tensor out = model.clean(s.noisy, frame_deltas(s));
  ErrorSums first, last, raw_last;
  first.add(out.narrow_rows(0, w), s.clean.narrow_rows(0, w));
  last.add(out.narrow_rows(T - w, T), s.clean.narrow_rows(T - w, T));
  raw_last.add(s.noisy.narrow_rows(T - w, T), s.clean.narrow_rows(T - w, T));
  return {static_cast<double>(T) / s.fps / 60.0, first.mse(), last.mse(), raw_last.mse()};
}

}  // namespace mograd
