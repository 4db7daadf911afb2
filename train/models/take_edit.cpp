#include "train/models/take_edit.h"

#include <algorithm>
#include <cstdlib>

#include "train/models/control_fit.h"

namespace mograd {
namespace {

// Per frame, how much of the model's output an edit's frames take: 1 on a changed frame,
// falling linearly to 0 over kEditBlendFrames either side.
std::vector<double> edit_blend(const std::vector<bool>& changed) {
  const auto T = static_cast<std::int64_t>(changed.size());
  std::vector<double> w(changed.size(), 0.0);
  for (std::int64_t t = 0; t < T; ++t) {
    if (!changed[t]) continue;
    for (std::int64_t k = -kEditBlendFrames; k <= kEditBlendFrames; ++k) {
      const std::int64_t u = t + k;
      if (u >= 0 && u < T)
        w[u] = std::max(w[u], 1.0 - static_cast<double>(std::abs(k)) / static_cast<double>(kEditBlendFrames + 1));
    }
  }
  return w;
}

}  // namespace

std::vector<bool> changed_frames(const Tensor& before, const Tensor& after) {
  const std::int64_t T = before.shape()[0], D = before.shape()[1];
  const float* a = before.data<float>();
  const float* b = after.data<float>();
  std::vector<bool> changed(static_cast<std::size_t>(T), false);
  for (std::int64_t t = 0; t < T; ++t)
    for (std::int64_t d = 0; d < D && !changed[t]; ++d) changed[t] = a[t * D + d] != b[t * D + d];
  return changed;
}

Tensor apply_control_edit(EditingSystem& model, const Tensor& weights, const Tensor& before, const Tensor& targets,
                          EditingMethod method, const EditOptions& options) {
  Tensor out = model.animate(targets, method);
  const std::int64_t T = out.shape()[0], C = out.shape()[1];
  const std::vector<bool> changed = changed_frames(before, targets);
  if (options.fit_controls)
    out = fit_controls(model.layout(), out, before, targets,
                       options.whole_take ? std::vector<bool>(static_cast<std::size_t>(T), true) : changed);
  float* y = out.data<float>();
  if (!options.whole_take) {
    const std::vector<double> w = edit_blend(changed);
    const float* x = weights.data<float>();
    for (std::int64_t t = 0; t < T; ++t)
      for (std::int64_t c = 0; c < C; ++c)
        y[t * C + c] = static_cast<float>(w[t] * y[t * C + c] + (1.0 - w[t]) * x[t * C + c]);
  }
  if (!options.raw)
    for (std::int64_t i = 0; i < T * C; ++i) y[i] = std::clamp(y[i], 0.0f, 1.0f);
  return out;
}

}  // namespace mograd
