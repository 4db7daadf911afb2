#include "train/eval/corpus_stats.h"

#include <algorithm>
#include <fmt/format.h>
#include <functional>
#include <limits>
#include <optional>

#include "train/eval/closure.h"
#include "train/eval/smoothing.h"
#include "train/face/rig.h"
#include "train/face/visemes.h"

namespace mograd {
namespace {

std::int64_t channel_index(const std::vector<std::string>& channels, const std::string& name) {
  auto it = std::find(channels.begin(), channels.end(), name);
  return it == channels.end() ? -1 : it - channels.begin();
}

// Lip contact inside runs of bilabial frames, for one track. Adds to runs/closed.
void count_bilabial_closures(const Sequence& s, const Tensor& track, const Rig& rig, std::int64_t& runs, std::int64_t& closed) {
  const Tensor gap = rig.distance_map({rig.distance_index(kLipGapDistance)})(track);  // [T, 1]: only the gap is measured
  const float* g = gap.data<float>();
  const std::int64_t T = s.frames();
  for (std::int64_t t = 0; t < T; ++t) {
    if (s.visemes[t] != kVisemeMBP) continue;
    double smallest = g[t];
    while (t + 1 < T && s.visemes[t + 1] == kVisemeMBP) smallest = std::min<double>(smallest, g[++t]);
    ++runs;
    closed += smallest < kLipContactCm;
  }
}

}  // namespace

CorpusStats corpus_stats(const Dataset& ds) {
  CorpusStats st;
  const std::size_t C = ds.channels.size();
  st.channels = ds.channels;
  st.channel_min.assign(C, std::numeric_limits<double>::infinity());
  st.channel_max.assign(C, -std::numeric_limits<double>::infinity());
  const std::vector<std::pair<std::string, std::function<Tensor(const Tensor&)>>> smoothers = {
      {"exp_0.3", [](const Tensor& x) { return exponential_smoothing(x, 0.3); }},
      {"exp_0.5", [](const Tensor& x) { return exponential_smoothing(x, 0.5); }},
      {"exp_0.8", [](const Tensor& x) { return exponential_smoothing(x, 0.8); }},
      {"gauss_1", [](const Tensor& x) { return gaussian_smoothing(x, 1.0); }},
      {"gauss_2", [](const Tensor& x) { return gaussian_smoothing(x, 2.0); }},
      {"gauss_5", [](const Tensor& x) { return gaussian_smoothing(x, 5.0); }}};
  std::vector<double> smoothed_se(smoothers.size(), 0.0);
  double noisy_se = 0.0, noisy_elements = 0.0, blink_clean = 0.0, blink_noisy = 0.0;
  std::int64_t blinks = 0, blinks_with_noisy = 0;
  const std::int64_t blink = channel_index(ds.channels, "eyeBlinkLeft");
  std::optional<Rig> rig;
  if (ds.rig) rig = Rig::from_data(*ds.rig, ds.channels);
  std::int64_t runs = 0, closed_clean = 0, noisy_runs = 0, closed_noisy = 0;
  for (const Sequence& s : ds.sequences) {
    const std::int64_t T = s.frames();
    st.frames += T;
    if (T > 1) st.minutes += (s.time.data<double>()[T - 1] - s.time.data<double>()[0]) / 60.0;
    const float* clean = s.clean.data<float>();
    for (std::int64_t t = 0; t < T; ++t)
      for (std::size_t c = 0; c < C; ++c) {
        st.channel_min[c] = std::min<double>(st.channel_min[c], clean[t * C + c]);
        st.channel_max[c] = std::max<double>(st.channel_max[c], clean[t * C + c]);
      }
    if (s.noisy.defined()) {
      ++st.noisy_sequences;
      double n = static_cast<double>(s.noisy.numel());
      noisy_se += mean_squared_error(s.noisy, s.clean) * n;
      noisy_elements += n;
      for (std::size_t k = 0; k < smoothers.size(); ++k) smoothed_se[k] += mean_squared_error(smoothers[k].second(s.noisy), s.clean) * n;
    }
    if (rig && !s.visemes.empty()) {
      count_bilabial_closures(s, s.clean, *rig, runs, closed_clean);
      if (s.noisy.defined()) count_bilabial_closures(s, s.noisy, *rig, noisy_runs, closed_noisy);
    }
    if (blink < 0) continue;
    // Blink events: from a rising crossing of 0.5 to the next falling one.
    for (std::int64_t t = 1; t < T; ++t) {
      if (!(clean[(t - 1) * C + blink] < 0.5f && clean[t * C + blink] >= 0.5f)) continue;
      std::int64_t end = t;
      while (end < T && clean[end * C + blink] >= 0.5f) ++end;
      double peak = 0.0, noisy_peak = 0.0;
      for (std::int64_t u = t; u < end; ++u) {
        peak = std::max<double>(peak, clean[u * C + blink]);
        if (s.noisy.defined()) noisy_peak = std::max<double>(noisy_peak, s.noisy.data<float>()[u * C + blink]);
      }
      ++blinks;
      blink_clean += peak;
      if (s.noisy.defined()) {
        ++blinks_with_noisy;
        blink_noisy += noisy_peak;
      }
      t = end;
    }
  }
  if (noisy_elements > 0) {
    st.noisy_mse = noisy_se / noisy_elements;
    for (std::size_t k = 0; k < smoothers.size(); ++k) st.smoothing.push_back({smoothers[k].first, smoothed_se[k] / noisy_elements});
    st.best = *std::min_element(st.smoothing.begin(), st.smoothing.end(),
                                [](const SmoothingResult& a, const SmoothingResult& b) { return a.mse < b.mse; });
  }
  if (st.minutes > 0) st.blinks_per_minute = static_cast<double>(blinks) / st.minutes;
  if (blinks) st.blink_depth_clean = blink_clean / static_cast<double>(blinks);
  if (blinks_with_noisy) st.blink_depth_noisy = blink_noisy / static_cast<double>(blinks_with_noisy);
  st.bilabial_runs = runs;
  if (runs) st.bilabial_closure_clean = static_cast<double>(closed_clean) / static_cast<double>(runs);
  if (noisy_runs) st.bilabial_closure_noisy = static_cast<double>(closed_noisy) / static_cast<double>(noisy_runs);
  return st;
}

}  // namespace mograd
