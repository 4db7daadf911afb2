#pragma once
// Rig: the linear "delta" face of THESIS.md (ch. 3), reduced to what the models need —
// a few landmark vertices and the inter-vertex distances measured on them.
//
//   positions(w) = neutral + Σ_c w_c Δ_c            (landmarks, [V, 3], centimetres)
//   d_k(w)       = (p_b − p_a)[axis] = d0_k + w · a_k  (each distance is linear in w)
//
// so the distances of a whole [T, C] weight sequence are one GEMM: D = W · A + d0.
//
// Coordinates are ARKit's face-anchor frame, in centimetres: x to the character's left
// (the viewer's right), y up, z forward (out of the face). "Left" channels and landmarks
// are the character's own left, as in ARKit's eyeBlinkLeft.
//
// Distance roles:
//   "loss"          the 6 loss distances (ch. 4 L_dis, ch. 6 discriminator input)
//   "control"       the 8 control parameters of ch. 5 (6 lower face, 2 eyelids)
//   "control_upper" brow heights (brow to upper eyelid, inner and outer, both sides): the
//                   seed names no controls for the ch. 5 upper-face network, so mograd
//                   adds these 4 (our addition, not the thesis's).
//
// standard_rig() is mograd's built-in face: 34 ARKit channels, 22 landmarks, 18 distances.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "autograd/var.h"
#include "tensor/tensor.h"
#include "train/data/sequence.h"

namespace mograd {

// The three networks of ch. 5, and the channel group each blendshape belongs to.
enum class FaceGroup { eyelids, upper_face, lower_face };
const char* face_group_name(FaceGroup group);               // "eyelids", "upper_face", "lower_face"
FaceGroup parse_face_group(std::string_view name);          // throws on an unknown name
// The group of a channel by name: the standard table for its 34 names, otherwise a prefix
// rule ("eye…" → eyelids, "brow…" → upper face, anything else → lower face).
FaceGroup default_channel_group(std::string_view channel);

inline constexpr const char* kRoleLoss = "loss";
inline constexpr const char* kRoleControl = "control";
inline constexpr const char* kRoleControlUpper = "control_upper";

// d = d0 + w · a for every distance at once.
struct DistanceCoefficients {
  Tensor d0;  // [D] float32, the distances at the neutral pose
  Tensor a;   // [C, D] float32, d(distance) / d(weight)
};

class Rig {
 public:
  // Validates everything (shapes, float32, unique names, vertex indices, axes, roles).
  // `landmarks` may be empty (names become "v0", "v1", …).
  Rig(std::vector<std::string> channels, std::vector<FaceGroup> groups, std::vector<std::string> landmarks,
      Tensor neutral, Tensor deltas, std::vector<RigDistance> distances);

  // A rig read from a file: RigData has no channel or landmark names, the dataset's
  // /channels gives the former; groups come from default_channel_group.
  static Rig from_data(const RigData& data, std::vector<std::string> channels,
                       std::vector<std::string> landmarks = {});
  RigData to_data() const;  // deep copies
  // The rig restricted to (and reordered as) `channels`, e.g. to match a dataset's or a
  // network's channel list (the ch. 5 regressor outputs 29 of the 34). Landmarks and
  // distances are kept; a channel this rig lacks is an error.
  Rig select_channels(const std::vector<std::string>& channels) const;

  // --- channels (blendshapes) ---
  std::int64_t num_channels() const { return static_cast<std::int64_t>(channels_.size()); }
  const std::vector<std::string>& channel_names() const { return channels_; }
  const std::vector<FaceGroup>& channel_groups() const { return groups_; }
  FaceGroup channel_group(std::int64_t c) const;
  std::int64_t channel_index(std::string_view name) const;  // throws when absent
  bool has_channel(std::string_view name) const;
  std::vector<std::int64_t> channels_in(FaceGroup group) const;  // ascending

  // --- landmarks ---
  std::int64_t num_landmarks() const { return static_cast<std::int64_t>(landmarks_.size()); }
  const std::vector<std::string>& landmark_names() const { return landmarks_; }
  std::int64_t landmark_index(std::string_view name) const;  // throws when absent
  const Tensor& neutral() const { return neutral_; }  // [V, 3]
  const Tensor& deltas() const { return deltas_; }    // [C, V, 3]
  // neutral + Σ w_c Δ_c: weights [C] → [V, 3], or [T, C] → [T, V, 3] (float32 or float64
  // weights; the result has the weights' dtype).
  Tensor landmark_positions(const Tensor& weights) const;

  // --- distances ---
  std::int64_t num_distances() const { return static_cast<std::int64_t>(distances_.size()); }
  const std::vector<RigDistance>& distance_definitions() const { return distances_; }
  std::int64_t distance_index(std::string_view name) const;  // throws when absent
  std::vector<std::int64_t> distance_indices(std::string_view role) const;  // in definition order
  // The ch. 5 group a distance serves: "control_upper" → upper face; otherwise the group
  // of the channels that move it most (Σ |a| per group), so eyelid distances → eyelids.
  FaceGroup distance_group(std::int64_t d) const;
  // Control distances ("control" or "control_upper") of one ch. 5 group.
  std::vector<std::int64_t> control_indices(FaceGroup group) const;

  const DistanceCoefficients& distance_coefficients() const { return coefficients_; }
  // The linear form, one GEMM: weights [T, C] → [T, D] (or [C] → [D]).
  Tensor distances(const Tensor& weights) const;
  // The same, differentiable in the weights ([T, C] → [T, D]).
  Var distances(const Var& weights) const;
  // The reference computation from landmark positions ([V, 3] → [D], [T, V, 3] → [T, D]).
  Tensor distances_from_landmarks(const Tensor& positions) const;

 private:
  std::vector<std::string> channels_;
  std::vector<FaceGroup> groups_;
  std::vector<std::string> landmarks_;
  Tensor neutral_, deltas_;
  std::vector<RigDistance> distances_;
  DistanceCoefficients coefficients_;
};

// mograd's built-in face (see rig.cpp for the tables).
Rig standard_rig();

}  // namespace mograd
