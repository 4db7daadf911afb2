#include "train/models/regressor_windows.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

#include "layers/losses.h"
#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/data/windows.h"
#include "train/loop/memory_budget.h"

namespace mograd {

GroupWindows GroupWindows::select(const std::vector<std::int64_t>& indices) const {
  return {index_select(controls, 0, indices), index_select(targets, 0, indices),
          valid.defined() ? index_select(valid, 0, indices) : Tensor()};
}

GroupWindows cut_group_windows(const EditingLayout& layout, const GroupLayout& group, const std::vector<Sequence>& sequences,
                               std::int64_t length, double overlap) {
  const std::vector<Window> windows = make_padded_windows(sequences, length, overlap);
  const auto N = static_cast<std::int64_t>(windows.size());
  const auto P = static_cast<std::int64_t>(group.controls.size()), K = static_cast<std::int64_t>(group.channels.size());
  const auto C = static_cast<std::int64_t>(layout.channels.size());
  // Every window is held at once, so overlapping windows repeat each frame (20 times at
  // --overlap 0.95): bounded before the allocation (train/loop/memory_budget.h).
  require_memory(4.0 * static_cast<double>(N) * static_cast<double>(length) * static_cast<double>(P + K),
                 fmt::format("[train regressor] {} windows of {} frames (--window {}, --overlap {}) of {} controls and {} "
                             "channels",
                             N, length, length, overlap, P, K),
                 "give a smaller --overlap, or train on less data");
  GroupWindows out{Tensor::empty({N, length, P}), Tensor::empty({N, length, K}), real_frame_mask(sequences, windows, length)};
  float* cp = out.controls.data<float>();
  float* tp = out.targets.data<float>();
  std::size_t measured = sequences.size();  // the sequence whose controls `controls` holds
  Tensor controls;
  for (const Window& w : windows) {
    const Sequence& s = sequences[w.sequence];
    if (w.sequence != measured) controls = layout.group_controls(layout.measure(s.clean), group), measured = w.sequence;
    const std::int64_t real = real_frames(sequences, w, length);
    const float* wp = s.clean.data<float>();
    for (std::int64_t k = 0; k < length; ++k) {
      const std::int64_t t = padded_frame(w, k, real);
      cp = std::copy_n(controls.data<float>() + t * P, P, cp);
      for (std::int64_t j = 0; j < K; ++j) *tp++ = wp[t * C + group.channels[j]];
    }
  }
  return out;
}

Var window_mse(const Var& prediction, const Var& target, const Tensor& valid) {
  if (!valid.defined()) return mse_loss(prediction, target);
  const std::int64_t T = valid.size(1), rate = T / prediction.size(1);
  std::vector<std::int64_t> frames;
  for (std::int64_t t = 0; t < T; t += rate) frames.push_back(t);
  return masked_mse_loss(prediction, target, rate == 1 ? valid : index_select(valid, 1, frames));
}

Tensor salt_and_pepper(const Tensor& controls, const EditingLayout& layout, const GroupLayout& group, double p, Generator& gen) {
  const auto P = static_cast<std::int64_t>(group.controls.size());
  if (controls.size(-1) != P) fail("[editing] salt and pepper: expected {} controls, got {}", P, controls.shape().str());
  Tensor out = controls.clone();
  float* v = out.data<float>();
  for (std::int64_t i = 0; i < out.numel(); ++i) {
    if (!gen.bernoulli(p)) continue;
    const std::int64_t d = group.controls[i % P];
    v[i] = (gen.bernoulli(0.5) ? layout.distance_max[d] : layout.distance_min[d]) - layout.distance_mean[d];
  }
  return out;
}

SequenceSplit split_train_val(const std::vector<Sequence>& sequences, double train_share, Generator& gen) {
  if (!(train_share > 0.0 && train_share < 1.0)) fail("[editing] the train share must be in (0, 1), got {}", train_share);
  const std::size_t n = sequences.size();
  if (n < 2) fail("[editing] {} training sequence(s): at least 2 are needed to hold one out for validation", n);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t i = n - 1; i > 0; --i) std::swap(order[i], order[gen.below(i + 1)]);
  const auto val = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround((1.0 - train_share) * n)), 1, n - 1);
  SequenceSplit split;
  for (std::size_t i = 0; i < n; ++i) (i < val ? split.val : split.train).push_back(sequences[order[i]]);
  return split;
}

}  // namespace mograd
