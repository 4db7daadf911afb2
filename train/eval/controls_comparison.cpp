#include "train/eval/controls_comparison.h"

#include <cmath>

#include "tensor/error.h"
#include "tensor/ops_linalg.h"
#include "train/models/inpaint_apply.h"

namespace mograd {

double ControlsComparison::mse(const EditingScore& score) const {
  double sse = 0, values = 0;
  for (std::size_t g : compared) sse += score.sse.at(g), values += static_cast<double>(score.values.at(g));
  return values > 0 ? sse / values : NAN;
}

ControlsComparison compare_from_controls(InpaintGenerator& generator, const DistanceMap& controls,
                                         const std::vector<EditingSystem*>& systems, const std::vector<Sequence>& takes,
                                         std::uint64_t seed) {
  if (takes.empty()) fail("[table 6.4] no takes to compare on");
  ControlsComparison r;
  r.editing = evaluate_editing(systems, takes, seed);
  const EditingLayout& layout = r.editing.layout;
  for (std::size_t g = 0; g < layout.groups.size(); ++g)
    if (layout.groups[g].group != FaceGroup::upper_face) {
      r.compared.push_back(g);
      r.compared_channels += static_cast<std::int64_t>(layout.groups[g].channels.size());
    }
  double sse = 0, values = 0;
  for (std::size_t k = 0; k < takes.size(); ++k) {
    const Tensor& truth = takes[k].clean;
    if (truth.shape()[1] != controls.num_channels())
      fail("[table 6.4] take '{}' has {} channels, the GAN's control distances {}", takes[k].id, truth.shape()[1],
           controls.num_channels());
    const std::int64_t T = truth.shape()[0];
    const Tensor filled = inpaint_take(generator, truth, {FrameGap{0, T}}, controls.relative(truth), seed + k);
    add_method_score(r.gan, score_editing_take(layout, truth, filled, r.editing.thresholds));
    const float *x = truth.data<float>(), *y = filled.data<float>();
    for (std::int64_t i = 0; i < truth.numel(); ++i) sse += std::pow(double(y[i]) - double(x[i]), 2);
    values += static_cast<double>(truth.numel());
  }
  r.gan_all_channels_mse = sse / values;
  return r;
}

}  // namespace mograd
