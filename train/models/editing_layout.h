#pragma once
// What the ch. 5 networks see of a face: per face group, the control distances that go in
// and the blendshape channels that come out, the rig's distances, and the statistics of the
// training data the networks and their evaluation rely on.
//
//   distances   w [T, C] → d [T, D], the rig's own (a DistanceMap, nonlinear: correctives,
//               Euclidean distances), kept in the model file (distance_map_state.h) so that
//               it is self-contained: the controls of an edited take are measured on the
//               character the model was trained on, ch. 5.2.1
//   group g     inputs: the rig's control distances of g (Rig::control_indices), minus their
//               train-set mean (ch. 5.2.3); outputs: the channels of g (Rig::channels_in);
//               L_distance: the rig's loss distances of g (lips for the lower face,
//               eyelids for the eyelids; none for the upper face)
//   statistics  per distance: train-set mean, min and max (salt-and-pepper noise draws the
//               extremes); per channel: train-set min and max (the plausibility test)
//
// Stored in a checkpoint's config (to_config / from_config) beside the distance map's
// tensors, which the EditingSystem module keeps as buffers.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tensor/tensor.h"
#include "train/data/sequence.h"
#include "layers/module.h"
#include "train/face/rig.h"

namespace mograd {

struct GroupLayout {
  FaceGroup group = FaceGroup::lower_face;
  std::vector<std::int64_t> channels;   // output channels, indices into EditingLayout::channels
  std::vector<std::int64_t> controls;   // input distances, indices into EditingLayout::distances
  std::vector<std::int64_t> closeness;  // the distances L_distance compares (may be empty)
};

struct EditingLayout {
  std::vector<std::string> channels;   // every channel, in the dataset's order
  std::vector<std::string> distances;  // every rig distance, in the rig's order
  DistanceMap rig_distances;           // every distance of the rig, over every channel
  std::vector<GroupLayout> groups;     // lower_face, upper_face, eyelids (those with controls)
  std::vector<float> distance_mean, distance_min, distance_max;  // [D], train set
  std::vector<float> channel_min, channel_max;                   // [C], train set

  // weights [T, C] float32 → distances [T, D] float32.
  Tensor measure(const Tensor& weights) const;
  // The inputs of group g's network: its control columns of distances [T, D], minus their
  // train-set means → [T, N_cp] float32.
  Tensor group_controls(const Tensor& distances, const GroupLayout& g) const;
  std::int64_t distance_index(const std::string& name) const;  // throws naming the known ones
  const GroupLayout& group(FaceGroup g) const;                 // throws when the model has none

  std::map<std::string, std::string> to_config() const;
  // The inverse of to_config, with the distance map's tensors from the checkpoint's weights
  // (an old model's d0 and a: a linear rig); `where` names the file in errors.
  static EditingLayout from_config(const std::map<std::string, std::string>& config, const StateDict& weights,
                                   const std::string& where);
};

// The layout of `rig` (channels in the rig's order) with statistics over the clean
// tracks of `train`. Fails when a group has no control distance or the sequences are empty.
EditingLayout make_editing_layout(const Rig& rig, const std::vector<Sequence>& train);

}  // namespace mograd
