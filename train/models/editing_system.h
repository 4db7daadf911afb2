#pragma once
// The whole ch. 5 editing model: one network per face group (the U-Net regressor with its
// stacked autoencoder, or the Holden baseline) over one EditingLayout, applied to whole
// sequences, and its checkpoint (model "regressor").
//
//   animate(distances [T, D]) → weights [T, C]: each group reads its control columns,
//   subtracts the train-set mean, runs its network in eval mode without a graph (the
//   sequence padded at the end, by repeating the last frame, to a multiple of the
//   network's pooling factor, then cropped), and writes its channels.
//
// Checkpoint config: system (ours | holden), the architecture (unet.widths,
// unet.blocks_per_level, holden.hidden, holden.kernel), the layout (EditingLayout's keys),
// and whatever the trainer adds (held-out subjects, hyperparameters). Weights:
// <group>.<network>.…, plus the rig's distance map as buffers (distance_map_state.h; an old model's
// distance_d0 / distance_a load as a linear rig).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "layers/unet.h"
#include "train/io/checkpoint.h"
#include "train/models/editing_layout.h"
#include "train/models/group_net.h"
#include "train/models/holden.h"

namespace mograd {

inline constexpr const char* kRegressorModel = "regressor";

enum class EditingArchitecture { ours, holden };

struct EditingConfig {
  EditingArchitecture system = EditingArchitecture::ours;
  // Fig. 5.6 gives no widths; three levels of 32/64/128 keep a 202-frame edit of all
  // three groups under the thesis's 15 ms on 2 cores (`mograd bench edit-infer`).
  std::vector<std::int64_t> widths = {32, 64, 128};
  int blocks_per_level = 2;
  HoldenOptions holden;
};

class EditingSystem : public Module {
 public:
  EditingSystem(EditingLayout layout, EditingConfig config, Generator& gen);
  std::string describe() const override;

  const EditingLayout& layout() const { return layout_; }
  const EditingConfig& config() const { return config_; }
  GroupNet& net(FaceGroup group);
  // The outputs this system has: ours → regressor, full; holden → holden.
  std::vector<EditingMethod> methods() const;

  // distances [T, D] float32 (every rig distance, as EditingLayout::measure gives them) →
  // weights [T, C] float32.
  Tensor animate(const Tensor& distances, EditingMethod method);

  // Weights, buffers and config (layout and architecture); the trainer adds the rest.
  Checkpoint checkpoint() const;
  // A checkpoint of model "regressor", architecture and layout from its config.
  static std::unique_ptr<EditingSystem> load(const std::string& path);
  static std::unique_ptr<EditingSystem> from_checkpoint(const Checkpoint& checkpoint, const std::string& path);

 private:
  EditingLayout layout_;
  EditingConfig config_;
  std::vector<std::shared_ptr<GroupNet>> nets_;  // in layout_.groups' order
};

// The architecture as config entries, and back (`where` names the file in errors).
std::map<std::string, std::string> editing_config_entries(const EditingConfig& config);
EditingConfig parse_editing_config(const std::map<std::string, std::string>& config, const std::string& where);

}  // namespace mograd
