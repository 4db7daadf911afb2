#include "train/models/editing_system.h"

#include <algorithm>
#include <limits>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "train/io/checkpoint_config.h"
#include "train/models/distance_map_state.h"
#include "train/models/regressor.h"

namespace mograd {

std::map<std::string, std::string> editing_config_entries(const EditingConfig& c) {
  return {{"system", c.system == EditingArchitecture::ours ? "ours" : "holden"},
          {"unet.widths", fmt::format("{}", fmt::join(c.widths, ","))},
          {"unet.blocks_per_level", std::to_string(c.blocks_per_level)},
          {"holden.hidden", std::to_string(c.holden.hidden)},
          {"holden.kernel", std::to_string(c.holden.kernel)}};
}

EditingConfig parse_editing_config(const std::map<std::string, std::string>& config, const std::string& where) {
  EditingConfig c;
  const std::string& system = config_value(config, "system", where);
  if (system == "ours") c.system = EditingArchitecture::ours;
  else if (system == "holden") c.system = EditingArchitecture::holden;
  else fail("{}: config 'system' is '{}', expected ours or holden", where, system);
  c.widths.clear();
  constexpr std::int64_t kNoBound = std::numeric_limits<std::int64_t>::max();  // the allocation bound limits sizes
  for (const std::string& width : config_list(config, "unet.widths", where))
    c.widths.push_back(parse_config_int(width, "unet.widths", where, 1, kNoBound));
  c.blocks_per_level = static_cast<int>(config_int(config, "unet.blocks_per_level", where, 1, std::numeric_limits<int>::max()));
  c.holden.hidden = config_int(config, "holden.hidden", where, 1, kNoBound);
  c.holden.kernel = config_int(config, "holden.kernel", where, 1, kNoBound);
  return c;
}

EditingSystem::EditingSystem(EditingLayout layout, EditingConfig config, Generator& gen)
    : layout_(std::move(layout)), config_(std::move(config)) {
  if (layout_.groups.empty()) fail("[editing] the layout has no face group");
  // The layout's distance map is the module's buffers (shared storage), so that a model
  // file holds it.
  for (auto& [name, tensor] : distance_map_buffers(layout_.rig_distances)) register_buffer(name, tensor);
  UNetOptions unet{.widths = config_.widths, .blocks_per_level = config_.blocks_per_level};
  for (const GroupLayout& g : layout_.groups) {
    const auto in = static_cast<std::int64_t>(g.controls.size()), out = static_cast<std::int64_t>(g.channels.size());
    std::shared_ptr<GroupNet> net;
    if (config_.system == EditingArchitecture::ours) net = std::make_shared<GroupEditor>(in, out, gen, unet);
    else net = std::make_shared<HoldenNet>(in, out, gen, config_.holden);
    nets_.push_back(register_module(face_group_name(g.group), net));
  }
}

std::string EditingSystem::describe() const {
  return fmt::format("EditingSystem({}, {} face groups)", config_.system == EditingArchitecture::ours ? "U-Net regressor + autoencoder" : "Holden 2016",
                     nets_.size());
}

GroupNet& EditingSystem::net(FaceGroup group) {
  for (std::size_t i = 0; i < nets_.size(); ++i)
    if (layout_.groups[i].group == group) return *nets_[i];
  fail("the model has no {} network", face_group_name(group));
}

std::vector<EditingMethod> EditingSystem::methods() const {
  if (config_.system == EditingArchitecture::holden) return {EditingMethod::holden};
  return {EditingMethod::regressor, EditingMethod::ours};
}

Tensor EditingSystem::animate(const Tensor& distances, EditingMethod method) {
  const auto D = static_cast<std::int64_t>(layout_.distances.size()), C = static_cast<std::int64_t>(layout_.channels.size());
  if (distances.rank() != 2 || distances.size(1) != D || distances.size(0) < 1 || distances.dtype() != Dtype::f32)
    fail("[editing] expected float32 control distances [T, {}] with T >= 1, got {}", D, distances.shape().str());
  NoGradGuard no_grad;
  eval();
  const std::int64_t T = distances.size(0);
  Tensor out = Tensor::zeros({T, C});
  float* o = out.data<float>();
  for (std::size_t i = 0; i < nets_.size(); ++i) {
    const GroupLayout& g = layout_.groups[i];
    const std::int64_t m = nets_[i]->length_multiple(), padded = (T + m - 1) / m * m;
    std::vector<std::int64_t> frames(static_cast<std::size_t>(padded));
    for (std::int64_t t = 0; t < padded; ++t) frames[t] = std::min(t, T - 1);
    const auto n = static_cast<std::int64_t>(g.controls.size());
    const Tensor c = index_select(layout_.group_controls(distances, g), 0, frames);
    const Tensor y = nets_[i]->run(Var(c.reshape({1, padded, n})), method).value();
    const float* yp = y.data<float>();
    const auto k = static_cast<std::int64_t>(g.channels.size());
    for (std::int64_t t = 0; t < T; ++t)
      for (std::int64_t j = 0; j < k; ++j) o[t * C + g.channels[j]] = yp[t * k + j];
  }
  return out;
}

Checkpoint EditingSystem::checkpoint() const {
  Checkpoint c;
  c.model = kRegressorModel;
  c.weights = state_dict();
  c.config = layout_.to_config();
  for (auto& [k, v] : editing_config_entries(config_)) c.config[k] = v;
  return c;
}

std::unique_ptr<EditingSystem> EditingSystem::from_checkpoint(const Checkpoint& checkpoint, const std::string& path) {
  EditingLayout layout = EditingLayout::from_config(checkpoint.config, checkpoint.weights, path);
  Generator unused;  // the weights come from the file
  EditingConfig config = parse_editing_config(checkpoint.config, path);
  const std::string what =
      config.system == EditingArchitecture::ours
          ? fmt::format("{}: config declares U-Nets of widths {}, {} blocks a level", path, fmt::join(config.widths, ","),
                        config.blocks_per_level)
          : fmt::format("{}: config declares Holden networks of {} hidden units, kernel {}", path, config.holden.hidden,
                        config.holden.kernel);
  auto system = build_under_budget(checkpoint, what, [&] {
    return std::make_unique<EditingSystem>(std::move(layout), std::move(config), unused);
  });
  Checkpoint current = checkpoint;  // an old model's distance buffers under today's names
  current.weights = with_current_distance_names(checkpoint.weights);
  load_weights(*system, current, path);
  return system;
}

std::unique_ptr<EditingSystem> EditingSystem::load(const std::string& path) {
  return from_checkpoint(load_checkpoint(path, kRegressorModel), path);
}

}  // namespace mograd
