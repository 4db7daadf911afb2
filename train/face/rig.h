#pragma once
// Rig: the "delta" face of THESIS.md (ch. 3) with corrective shapes, reduced to what the
// models need — a few landmark vertices and the distances measured on them as on a mesh.
//
//   positions(w) = neutral + Σ_c w_c Δ_c + Σ_k w_{a_k} w_{b_k} Δ^corr_k   (landmarks, [V, 3], cm)
//   d_k(w)       = (p_b − p_a)[axis]        an axis distance (signed: lip and eyelid gaps)
//                = |p_b − p_a|_ε            a Euclidean one (axis 'e'; smoothed at 0, see
//                                           distance_map.h)
//
// A corrective is the shape two channels make together beyond their sum (jawOpen with
// mouthClose: the closed lips roll forward and the corners come in), so the distances are
// not linear in the weights: controls → weights (ch. 5) is a regression again, not a linear
// solve. Rig::distances evaluates them exactly (DistanceMap: one GEMM for the channels, one
// for the pair products, the lengths of the Euclidean ones); distances_from_landmarks is
// the reference computation through the landmark positions. neutral_linearisation() is only
// their tangent at the neutral face, for the few uses that want a sensitivity, never a
// substitute for the distances.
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
// standard_rig() is mograd's built-in face: 34 ARKit channels, 22 landmarks, 18 distances
// (4 of them Euclidean), 11 correctives.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "autograd/var.h"
#include "tensor/tensor.h"
#include "train/data/sequence.h"
#include "train/face/distance_map.h"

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

class Rig {
 public:
  // Validates everything (shapes, float32, unique names, vertex indices, axes, roles).
  // `landmarks` may be empty (names become "v0", "v1", …); without correctives the rig is
  // linear (corrective_deltas [K, V, 3] float32, undefined when K = 0).
  Rig(std::vector<std::string> channels, std::vector<FaceGroup> groups, std::vector<std::string> landmarks,
      Tensor neutral, Tensor deltas, std::vector<RigDistance> distances, std::vector<RigCorrective> correctives = {},
      Tensor corrective_deltas = Tensor());

  // A rig read from a file: RigData has no channel or landmark names, the dataset's
  // /channels gives the former; groups come from default_channel_group.
  static Rig from_data(const RigData& data, std::vector<std::string> channels,
                       std::vector<std::string> landmarks = {});
  RigData to_data() const;  // deep copies
  // The rig restricted to (and reordered as) `channels`, e.g. to match a dataset's or a
  // network's channel list (the ch. 5 regressor outputs 29 of the 34). Landmarks and
  // distances are kept, correctives whose two channels are kept too (the others weigh 0
  // with a channel at 0); a channel this rig lacks is an error.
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
  const std::vector<RigCorrective>& correctives() const { return correctives_; }
  const Tensor& corrective_deltas() const { return corrective_deltas_; }  // [K, V, 3] or undefined
  // neutral + Σ w_c Δ_c + Σ_k w_a w_b Δ^corr_k: weights [C] → [V, 3], or [T, C] → [T, V, 3]
  // (float32 or float64 weights; the result has the weights' dtype).
  Tensor landmark_positions(const Tensor& weights) const;

  // --- distances ---
  std::int64_t num_distances() const { return static_cast<std::int64_t>(distances_.size()); }
  const std::vector<RigDistance>& distance_definitions() const { return distances_; }
  std::int64_t distance_index(std::string_view name) const;  // throws when absent
  std::vector<std::int64_t> distance_indices(std::string_view role) const;  // in definition order
  // The ch. 5 group a distance serves: "control_upper" → upper face; otherwise the group
  // of the channels that move it most at the neutral face (Σ |∂d/∂w| per group), so
  // eyelid distances → eyelids.
  FaceGroup distance_group(std::int64_t d) const;
  // Control distances ("control" or "control_upper") of one ch. 5 group.
  std::vector<std::int64_t> control_indices(FaceGroup group) const;

  // The distances, exactly: weights [..., C] → [..., D] (float32 or float64).
  Tensor distances(const Tensor& weights) const;
  // The same, differentiable in the weights to any order.
  Var distances(const Var& weights) const;
  // Only the distances `which` (or those of one role), as a self-contained map: what a
  // consumer that needs a few distances keeps (a loss, a checkpoint).
  DistanceMap distance_map(const std::vector<std::int64_t>& which) const;
  DistanceMap distance_map(std::string_view role) const;
  const DistanceMap& distance_map() const { return all_distances_; }  // every distance
  // d0 and the Jacobian at the neutral pose: the tangent of distances(), exact at w = 0 only.
  const DistanceCoefficients& neutral_linearisation() const { return neutral_linearisation_; }
  // The reference computation from landmark positions ([V, 3] → [D], [T, V, 3] → [T, D]).
  Tensor distances_from_landmarks(const Tensor& positions) const;

 private:
  std::vector<std::string> channels_;
  std::vector<FaceGroup> groups_;
  std::vector<std::string> landmarks_;
  Tensor neutral_, deltas_;
  std::vector<RigDistance> distances_;
  std::vector<RigCorrective> correctives_;
  Tensor corrective_deltas_;
  DistanceMap all_distances_;
  DistanceCoefficients neutral_linearisation_;
};

// mograd's built-in face (see rig.cpp for the tables).
Rig standard_rig();

}  // namespace mograd
