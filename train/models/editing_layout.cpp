#include "train/models/editing_layout.h"

#include <algorithm>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <limits>

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"
#include "train/io/checkpoint_config.h"
#include "train/models/distance_map_state.h"

namespace mograd {
namespace {

constexpr FaceGroup kGroups[] = {FaceGroup::lower_face, FaceGroup::upper_face, FaceGroup::eyelids};

std::vector<float> config_floats(const ConfigMap& config, const std::string& key, std::size_t count, const std::string& where) {
  const std::vector<double> values = config_numbers(config, key, where, count);
  return {values.begin(), values.end()};
}

template <class T> std::string join_numbers(const std::vector<T>& values) {
  std::string out;
  for (std::size_t i = 0; i < values.size(); ++i) out += fmt::format("{}{:.9g}", i ? "," : "", static_cast<double>(values[i]));
  return out;
}

}  // namespace

Tensor EditingLayout::measure(const Tensor& weights) const {
  const std::int64_t C = rig_distances.num_channels();
  if (weights.rank() != 2 || weights.size(1) != C || weights.dtype() != Dtype::f32)
    fail("[editing] expected float32 weights [T, {}], got {} {}", C, weights.shape().str(), dtype_name(weights.dtype()));
  return rig_distances(weights);
}

Tensor EditingLayout::group_controls(const Tensor& distances, const GroupLayout& g) const {
  std::vector<double> mean;
  for (std::int64_t d : g.controls) mean.push_back(distance_mean[d]);
  return sub(index_select(distances, 1, g.controls), Tensor::from(mean, {static_cast<std::int64_t>(mean.size())}));
}

std::int64_t EditingLayout::distance_index(const std::string& name) const {
  const auto it = std::find(distances.begin(), distances.end(), name);
  if (it == distances.end()) fail("no distance '{}' in the model's rig (it has {})", name, fmt::join(distances, ", "));
  return it - distances.begin();
}

const GroupLayout& EditingLayout::group(FaceGroup g) const {
  for (const GroupLayout& l : groups)
    if (l.group == g) return l;
  fail("the model has no {} network", face_group_name(g));
}

std::map<std::string, std::string> EditingLayout::to_config() const {
  std::map<std::string, std::string> c;
  c["layout.channels"] = fmt::format("{}", fmt::join(channels, ","));
  c["layout.distances"] = fmt::format("{}", fmt::join(distances, ","));
  write_distance_map_config(rig_distances, "layout.", c);
  std::vector<std::string> names;
  for (const GroupLayout& g : groups) {
    const std::string p = fmt::format("layout.{}.", face_group_name(g.group));
    names.push_back(face_group_name(g.group));
    c[p + "channels"] = join_numbers(g.channels);
    c[p + "controls"] = join_numbers(g.controls);
    c[p + "closeness"] = join_numbers(g.closeness);
  }
  c["layout.groups"] = fmt::format("{}", fmt::join(names, ","));
  c["layout.distance_mean"] = join_numbers(distance_mean);
  c["layout.distance_min"] = join_numbers(distance_min);
  c["layout.distance_max"] = join_numbers(distance_max);
  c["layout.channel_min"] = join_numbers(channel_min);
  c["layout.channel_max"] = join_numbers(channel_max);
  return c;
}

EditingLayout EditingLayout::from_config(const std::map<std::string, std::string>& config, const StateDict& weights,
                                         const std::string& where) {
  EditingLayout l;
  l.channels = config_list(config, "layout.channels", where, true);
  require_distinct_names(l.channels, "layout.channels", where);
  l.distances = config_list(config, "layout.distances", where, true);
  const auto C = static_cast<std::int64_t>(l.channels.size()), D = static_cast<std::int64_t>(l.distances.size());
  l.rig_distances = read_distance_map(config, "layout.", weights, where);
  if (l.rig_distances.num_distances() != D || l.rig_distances.num_channels() != C)
    fail("{}: the rig's distance tensors map {} channels to {} distances, expected {} to {}", where,
         l.rig_distances.num_channels(), l.rig_distances.num_distances(), C, D);
  for (const std::string& name : config_list(config, "layout.groups", where, true)) {
    GroupLayout g;
    try {
      g.group = parse_face_group(name);
    } catch (const Error&) {
      fail("{}: config 'layout.groups' names '{}', not a face group", where, name);
    }
    const std::string p = fmt::format("layout.{}.", name);
    g.channels = config_indices(config, p + "channels", where, C);
    g.controls = config_indices(config, p + "controls", where, D);
    g.closeness = config_indices(config, p + "closeness", where, D);
    l.groups.push_back(std::move(g));
  }
  l.distance_mean = config_floats(config, "layout.distance_mean", D, where);
  l.distance_min = config_floats(config, "layout.distance_min", D, where);
  l.distance_max = config_floats(config, "layout.distance_max", D, where);
  l.channel_min = config_floats(config, "layout.channel_min", C, where);
  l.channel_max = config_floats(config, "layout.channel_max", C, where);
  return l;
}

EditingLayout make_editing_layout(const Rig& rig, const std::vector<Sequence>& train) {
  if (train.empty()) fail("[editing] no training sequences to take the control statistics from");
  EditingLayout l;
  l.channels = rig.channel_names();
  for (const RigDistance& d : rig.distance_definitions()) l.distances.push_back(d.name);
  // A copy of the rig's map with storage of its own: the system's buffers share it.
  std::vector<std::int64_t> every(rig.num_distances());
  for (std::size_t k = 0; k < every.size(); ++k) every[k] = static_cast<std::int64_t>(k);
  l.rig_distances = rig.distance_map(every);
  const std::vector<std::int64_t> loss = rig.distance_indices(kRoleLoss);
  for (FaceGroup g : kGroups) {
    GroupLayout gl;
    gl.group = g;
    gl.channels = rig.channels_in(g);
    gl.controls = rig.control_indices(g);
    for (std::int64_t d : loss)
      if (rig.distance_group(d) == g) gl.closeness.push_back(d);
    if (gl.channels.empty()) continue;  // a rig without this part of the face
    if (gl.controls.empty())
      fail("[editing] the rig has {} channels of the {} but no control distance for them", gl.channels.size(),
           face_group_name(g));
    l.groups.push_back(std::move(gl));
  }

  const std::int64_t C = rig.num_channels(), D = rig.num_distances();
  constexpr float inf = std::numeric_limits<float>::infinity();
  l.distance_min.assign(D, inf);
  l.distance_max.assign(D, -inf);
  l.channel_min.assign(C, inf);
  l.channel_max.assign(C, -inf);
  std::vector<double> sum(D, 0.0);
  std::int64_t frames = 0;
  for (const Sequence& s : train) {
    if (s.clean.size(1) != C) fail("[editing] sequence '{}' has {} channels, the rig {}", s.id, s.clean.size(1), C);
    const Tensor d = l.measure(s.clean);
    const float* dp = d.data<float>();
    const float* wp = s.clean.data<float>();
    for (std::int64_t t = 0; t < s.frames(); ++t) {
      for (std::int64_t k = 0; k < D; ++k) {
        const float v = dp[t * D + k];
        sum[k] += v;
        l.distance_min[k] = std::min(l.distance_min[k], v);
        l.distance_max[k] = std::max(l.distance_max[k], v);
      }
      for (std::int64_t c = 0; c < C; ++c) {
        l.channel_min[c] = std::min(l.channel_min[c], wp[t * C + c]);
        l.channel_max[c] = std::max(l.channel_max[c], wp[t * C + c]);
      }
    }
    frames += s.frames();
  }
  if (frames == 0) fail("[editing] the training sequences have no frames");
  for (std::int64_t k = 0; k < D; ++k) l.distance_mean.push_back(static_cast<float>(sum[k] / static_cast<double>(frames)));
  return l;
}

}  // namespace mograd
