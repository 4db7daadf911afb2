#include "train/eval/plausibility.h"

#include <algorithm>
#include <cmath>

#include "tensor/random.h"
#include "train/models/regressor_windows.h"

namespace mograd {
namespace {

std::vector<std::int64_t> distances_named(const EditingLayout& layout, const std::string& prefix) {
  std::vector<std::int64_t> out;
  for (std::size_t d = 0; d < layout.distances.size(); ++d)
    if (layout.distances[d].starts_with(prefix)) out.push_back(static_cast<std::int64_t>(d));
  return out;
}

// f(value, distance column) on every frame of the columns.
template <class F> void for_columns(Tensor& distances, const std::vector<std::int64_t>& columns, F f) {
  const std::int64_t T = distances.size(0), D = distances.size(1);
  float* v = distances.data<float>();
  for (std::int64_t t = 0; t < T; ++t)
    for (std::int64_t k : columns) v[t * D + k] = f(v[t * D + k], k);
}

}  // namespace

void Plausibility::add(const Plausibility& o) {
  frames += o.frames;
  implausible += o.implausible;
  out_of_range += o.out_of_range;
  lips_crossed += o.lips_crossed;
  lids_crossed += o.lids_crossed;
}

double Plausibility::share() const { return frames ? static_cast<double>(implausible) / static_cast<double>(frames) : NAN; }

Plausibility check_plausibility(const EditingLayout& layout, const Tensor& weights) {
  const Tensor d = layout.measure(weights);
  const std::vector<std::int64_t> lips = distances_named(layout, "lip_gap"), lids = distances_named(layout, "eyelid_gap");
  const std::int64_t T = weights.size(0), C = weights.size(1), D = d.size(1);
  const float* w = weights.data<float>();
  const float* dp = d.data<float>();
  Plausibility p;
  p.frames = T;
  auto crossed = [&](std::int64_t t, const std::vector<std::int64_t>& columns) {
    return std::any_of(columns.begin(), columns.end(), [&](std::int64_t k) { return dp[t * D + k] < -kCrossingCm; });
  };
  for (std::int64_t t = 0; t < T; ++t) {
    bool out = false;
    for (std::int64_t c = 0; c < C; ++c) {
      const float v = w[t * C + c];
      out |= !(v >= layout.channel_min[c] - kRangeMargin && v <= layout.channel_max[c] + kRangeMargin);
    }
    const bool l = crossed(t, lips), e = crossed(t, lids);
    p.out_of_range += out;
    p.lips_crossed += l;
    p.lids_crossed += e;
    p.implausible += out || l || e;
  }
  return p;
}

const std::vector<Scenario>& robustness_scenarios() {
  static const std::vector<Scenario> scenarios{
      {"unedited", "the take's own controls (the reference: how plausible the plain output is)",
       [](Tensor&, const EditingLayout&, Generator&) {}},
      {"mouth_x2.5", "inner-lip opening x2.5: the mouth opened beyond anything in the data",
       [](Tensor& d, const EditingLayout& l, Generator&) {
         for_columns(d, {l.distance_index("inner_lip_vertical")}, [](float v, std::int64_t) { return 2.5f * v; });
       }},
      {"mouth_held_open", "inner-lip opening held at the data's maximum while the other mouth controls still close",
       [](Tensor& d, const EditingLayout& l, Generator&) {
         const std::int64_t k = l.distance_index("inner_lip_vertical");
         for_columns(d, {k}, [&](float, std::int64_t) { return l.distance_max[k]; });
       }},
      {"mouth_wide_and_open", "inner-lip opening and mouth width both at the data's maximum: two controls the "
       "face never combines (a wide mouth narrows its opening, a wide-open jaw narrows the mouth)",
       [](Tensor& d, const EditingLayout& l, Generator&) {
         const std::int64_t open = l.distance_index("inner_lip_vertical"), wide = l.distance_index("inner_lip_horizontal");
         for_columns(d, {open, wide}, [&](float, std::int64_t k) { return l.distance_max[k]; });
       }},
      {"eyelids_cross", "eyelid distances pushed twice as far from their mean: blinks ask the lids to cross",
       [](Tensor& d, const EditingLayout& l, Generator&) {
         for_columns(d, {l.distance_index("eyelid_left"), l.distance_index("eyelid_right")},
                     [&](float v, std::int64_t k) { return l.distance_mean[k] + 2.0f * (v - l.distance_mean[k]); });
       }},
      {"salt_and_pepper", "20 % of all control values at their data minimum or maximum (stage 2's noise)",
       [](Tensor& d, const EditingLayout& l, Generator& gen) {
         const std::int64_t D = d.size(1);
         float* v = d.data<float>();
         for (const GroupLayout& g : l.groups) {
           const Tensor noisy = salt_and_pepper(l.group_controls(d, g), l, g, 0.2, gen);
           const float* n = noisy.data<float>();
           const auto P = static_cast<std::int64_t>(g.controls.size());
           for (std::int64_t t = 0; t < d.size(0); ++t)
             for (std::int64_t j = 0; j < P; ++j) v[t * D + g.controls[j]] = n[t * P + j] + l.distance_mean[g.controls[j]];
         }
       }},
  };
  return scenarios;
}

}  // namespace mograd
