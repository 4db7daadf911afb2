#include "train/face/rig.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_set>

#include "autograd/ops.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"

namespace mograd {

namespace {

// ---------------------------------------------------------------------------------------
// The 34 channels (exact ARKit ARFaceAnchor.BlendShapeLocation raw values) and their ch. 5
// group. Left out of ARKit's 52: eyeLook* (8, gaze, not expression), jawForward/Left/Right,
// mouthDimpleLeft/Right, cheekSquintLeft/Right, noseSneerLeft/Right, tongueOut.
// 23 lower face + 6 eyelids + 5 upper face.
struct ChannelRow {
  const char* name;
  FaceGroup group;
};
constexpr std::array<ChannelRow, 34> kChannels{{
    {"jawOpen", FaceGroup::lower_face},
    {"mouthClose", FaceGroup::lower_face},
    {"mouthFunnel", FaceGroup::lower_face},
    {"mouthPucker", FaceGroup::lower_face},
    {"mouthLeft", FaceGroup::lower_face},
    {"mouthRight", FaceGroup::lower_face},
    {"mouthSmileLeft", FaceGroup::lower_face},
    {"mouthSmileRight", FaceGroup::lower_face},
    {"mouthFrownLeft", FaceGroup::lower_face},
    {"mouthFrownRight", FaceGroup::lower_face},
    {"mouthStretchLeft", FaceGroup::lower_face},
    {"mouthStretchRight", FaceGroup::lower_face},
    {"mouthRollLower", FaceGroup::lower_face},
    {"mouthRollUpper", FaceGroup::lower_face},
    {"mouthShrugLower", FaceGroup::lower_face},
    {"mouthShrugUpper", FaceGroup::lower_face},
    {"mouthPressLeft", FaceGroup::lower_face},
    {"mouthPressRight", FaceGroup::lower_face},
    {"mouthLowerDownLeft", FaceGroup::lower_face},
    {"mouthLowerDownRight", FaceGroup::lower_face},
    {"mouthUpperUpLeft", FaceGroup::lower_face},
    {"mouthUpperUpRight", FaceGroup::lower_face},
    {"cheekPuff", FaceGroup::lower_face},
    {"eyeBlinkLeft", FaceGroup::eyelids},
    {"eyeBlinkRight", FaceGroup::eyelids},
    {"eyeWideLeft", FaceGroup::eyelids},
    {"eyeWideRight", FaceGroup::eyelids},
    {"eyeSquintLeft", FaceGroup::eyelids},
    {"eyeSquintRight", FaceGroup::eyelids},
    {"browDownLeft", FaceGroup::upper_face},
    {"browDownRight", FaceGroup::upper_face},
    {"browInnerUp", FaceGroup::upper_face},
    {"browOuterUpLeft", FaceGroup::upper_face},
    {"browOuterUpRight", FaceGroup::upper_face},
}};

// ---------------------------------------------------------------------------------------
// The 22 landmarks: name, mirror (its counterpart across x = 0), neutral position in cm.
// Neutral face: lips relaxed and just apart (0.2 cm at the middle, 0.15 cm at the thirds),
// mouth 5 cm wide, eyelid gap 1 cm, inner / outer brow 1.5 / 1.7 cm above the upper lid.
enum L : int {
  nose_bridge,
  upper_lip_outer_mid,
  upper_lip_inner_mid,
  lower_lip_inner_mid,
  lower_lip_outer_mid,
  upper_lip_inner_left,
  lower_lip_inner_left,
  upper_lip_inner_right,
  lower_lip_inner_right,
  mouth_corner_left,
  mouth_corner_right,
  chin,
  upper_eyelid_left,
  lower_eyelid_left,
  upper_eyelid_right,
  lower_eyelid_right,
  brow_inner_left,
  brow_outer_left,
  brow_inner_right,
  brow_outer_right,
  cheek_left,
  cheek_right,
  kNumLandmarks
};
struct LandmarkRow {
  const char* name;
  L mirror;
  double x, y, z;
};
constexpr std::array<LandmarkRow, kNumLandmarks> kLandmarks{{
    {"nose_bridge", nose_bridge, 0.0, 3.6, 10.2},
    {"upper_lip_outer_mid", upper_lip_outer_mid, 0.0, -2.4, 10.6},
    {"upper_lip_inner_mid", upper_lip_inner_mid, 0.0, -3.2, 10.3},
    {"lower_lip_inner_mid", lower_lip_inner_mid, 0.0, -3.4, 10.2},
    {"lower_lip_outer_mid", lower_lip_outer_mid, 0.0, -4.4, 10.1},
    {"upper_lip_inner_left", upper_lip_inner_right, 0.85, -3.25, 10.0},
    {"lower_lip_inner_left", lower_lip_inner_right, 0.85, -3.40, 9.9},
    {"upper_lip_inner_right", upper_lip_inner_left, -0.85, -3.25, 10.0},
    {"lower_lip_inner_right", lower_lip_inner_left, -0.85, -3.40, 9.9},
    {"mouth_corner_left", mouth_corner_right, 2.5, -3.4, 8.9},
    {"mouth_corner_right", mouth_corner_left, -2.5, -3.4, 8.9},
    {"chin", chin, 0.0, -7.4, 9.4},
    {"upper_eyelid_left", upper_eyelid_right, 3.2, 3.9, 8.2},
    {"lower_eyelid_left", lower_eyelid_right, 3.2, 2.9, 8.1},
    {"upper_eyelid_right", upper_eyelid_left, -3.2, 3.9, 8.2},
    {"lower_eyelid_right", lower_eyelid_left, -3.2, 2.9, 8.1},
    {"brow_inner_left", brow_inner_right, 1.6, 5.4, 9.3},
    {"brow_outer_left", brow_outer_right, 4.8, 5.6, 7.3},
    {"brow_inner_right", brow_inner_left, -1.6, 5.4, 9.3},
    {"brow_outer_right", brow_outer_left, -4.8, 5.6, 7.3},
    {"cheek_left", cheek_right, 4.2, -0.8, 8.6},
    {"cheek_right", cheek_left, -4.2, -0.8, 8.6},
}};

bool is_centre(L l) { return kLandmarks[l].mirror == l; }

// ---------------------------------------------------------------------------------------
// Displacements (cm per unit weight). Three kinds of entry:
//   Centre   a channel without a side (jawOpen): moves on centre and left landmarks are
//            given, the left ones are mirrored onto the right.
//   Pair     a ...Left / ...Right pair: the Left channel's moves as given, the Right
//            channel's the mirror image (landmark mirrored, dx negated).
// So the rig is exactly symmetric by construction.
struct Move {
  L landmark;
  double dx, dy, dz;
};
struct DeltaRow {
  const char* name;  // centre channel, or the pair's stem ("mouthSmile" → …Left, …Right)
  bool pair;
  std::vector<Move> moves;  // centre / left side only
};

const std::vector<DeltaRow>& delta_table() {
  static const std::vector<DeltaRow> table = {
      // --- lower face -------------------------------------------------------------------
      // Jaw rotation: chin −1.9 cm, lower lip −1.7 cm; corners follow part way, move in.
      {"jawOpen", false,
       {{chin, 0, -1.9, -0.5},
        {lower_lip_inner_mid, 0, -1.7, -0.3},
        {lower_lip_outer_mid, 0, -1.75, -0.35},
        {lower_lip_inner_left, 0, -1.5, -0.3},
        {mouth_corner_left, -0.2, -0.8, -0.2},
        {cheek_left, 0, -0.3, 0}}},
      // Lips close independently of the jaw (ARKit semantics): at jawOpen = mouthClose = 1
      // the lip gaps are exactly 0 (0.2 + 1.7 − 1.9 at the middle, 0.15 + 1.5 − 1.65 at the
      // thirds). Meant to be used with mouthClose ≤ jawOpen, as in ARKit.
      {"mouthClose", false,
       {{upper_lip_inner_mid, 0, -0.6, 0},
        {upper_lip_outer_mid, 0, -0.5, 0},
        {lower_lip_inner_mid, 0, 1.3, 0.3},
        {lower_lip_outer_mid, 0, 1.25, 0.3},
        {upper_lip_inner_left, 0, -0.5, 0},
        {lower_lip_inner_left, 0, 1.15, 0.25},
        {mouth_corner_left, 0.1, 0.4, 0.1}}},
      // Lips flare forward and part, corners come in.
      {"mouthFunnel", false,
       {{upper_lip_inner_mid, 0, 0.25, 0.5},
        {lower_lip_inner_mid, 0, -0.25, 0.5},
        {upper_lip_outer_mid, 0, 0.3, 0.7},
        {lower_lip_outer_mid, 0, -0.3, 0.7},
        {upper_lip_inner_left, -0.3, 0.3, 0.4},
        {lower_lip_inner_left, -0.3, -0.3, 0.4},
        {mouth_corner_left, -0.9, 0, 0.3}}},
      // Lips pushed forward and together, mouth narrows by 2.4 cm.
      {"mouthPucker", false,
       {{upper_lip_inner_mid, 0, -0.05, 0.8},
        {lower_lip_inner_mid, 0, 0.05, 0.8},
        {upper_lip_outer_mid, 0, 0, 1.0},
        {lower_lip_outer_mid, 0, 0, 1.0},
        {upper_lip_inner_left, -0.4, -0.05, 0.6},
        {lower_lip_inner_left, -0.4, 0.05, 0.6},
        {mouth_corner_left, -1.2, 0, 0.4}}},
      // The whole mouth slides 0.8 cm to the character's left (mirror: right).
      {"mouth", true,
       {{upper_lip_inner_mid, 0.8, 0, 0},
        {lower_lip_inner_mid, 0.8, 0, 0},
        {upper_lip_outer_mid, 0.8, 0, 0},
        {lower_lip_outer_mid, 0.8, 0, 0},
        {upper_lip_inner_left, 0.8, 0, 0},
        {lower_lip_inner_left, 0.8, 0, 0},
        {upper_lip_inner_right, 0.8, 0, 0},
        {lower_lip_inner_right, 0.8, 0, 0},
        {mouth_corner_left, 0.6, 0, -0.1},
        {mouth_corner_right, 0.9, 0, 0.1},
        {chin, 0.2, 0, 0}}},
      // Corner up 0.9 cm and out 0.5 cm, cheek raised.
      {"mouthSmile", true,
       {{mouth_corner_left, 0.5, 0.9, -0.3},
        {upper_lip_inner_left, 0.15, 0.15, -0.05},
        {lower_lip_inner_left, 0.15, 0.05, -0.05},
        {upper_lip_inner_mid, 0.05, 0.05, 0},
        {cheek_left, 0, 0.5, 0.2}}},
      // Corner down 0.6 cm.
      {"mouthFrown", true,
       {{mouth_corner_left, 0.1, -0.6, -0.1},
        {upper_lip_inner_left, 0, -0.1, 0},
        {lower_lip_inner_left, 0, -0.1, 0},
        {lower_lip_outer_mid, 0, -0.05, 0}}},
      // Corner pulled out and down (platysma).
      {"mouthStretch", true,
       {{mouth_corner_left, 0.7, -0.3, -0.2},
        {upper_lip_inner_left, 0.2, 0, 0},
        {lower_lip_inner_left, 0.2, -0.2, 0},
        {lower_lip_inner_mid, 0.05, -0.1, 0},
        {chin, 0, -0.05, 0}}},
      // Lower lip rolls in: its outer edge goes up and back.
      {"mouthRollLower", false,
       {{lower_lip_outer_mid, 0, 0.4, -0.5},
        {lower_lip_inner_mid, 0, 0.1, -0.3},
        {lower_lip_inner_left, 0, 0.1, -0.25}}},
      {"mouthRollUpper", false,
       {{upper_lip_outer_mid, 0, -0.4, -0.5},
        {upper_lip_inner_mid, 0, -0.1, -0.3},
        {upper_lip_inner_left, 0, -0.1, -0.25}}},
      // Chin raise (mentalis): chin up 0.6 cm, lower lip pushed up 0.3 cm.
      {"mouthShrugLower", false,
       {{chin, 0, 0.6, 0.2},
        {lower_lip_outer_mid, 0, 0.3, 0.2},
        {lower_lip_inner_mid, 0, 0.25, 0.1},
        {lower_lip_inner_left, 0, 0.2, 0.1}}},
      {"mouthShrugUpper", false,
       {{upper_lip_outer_mid, 0, 0.3, 0.15},
        {upper_lip_inner_mid, 0, 0.2, 0.1},
        {upper_lip_inner_left, 0, 0.15, 0.1}}},
      // Lips pressed on one side: both sides at 1 close every neutral lip gap exactly
      // (0.2 at the middle: 0.05 + 0.05 per side; 0.15 at a third, all from its own side).
      {"mouthPress", true,
       {{upper_lip_inner_left, 0, -0.075, 0},
        {lower_lip_inner_left, 0, 0.075, 0},
        {upper_lip_inner_mid, 0, -0.05, 0},
        {lower_lip_inner_mid, 0, 0.05, 0},
        {upper_lip_outer_mid, 0, -0.1, -0.05},
        {lower_lip_outer_mid, 0, 0.1, -0.05},
        {mouth_corner_left, 0.1, 0, 0}}},
      {"mouthLowerDown", true,
       {{lower_lip_inner_left, 0, -0.6, 0.1},
        {lower_lip_inner_mid, 0, -0.3, 0.05},
        {lower_lip_outer_mid, 0, -0.3, 0.05},
        {mouth_corner_left, 0, -0.1, 0}}},
      {"mouthUpperUp", true,
       {{upper_lip_inner_left, 0, 0.5, 0.1},
        {upper_lip_inner_mid, 0, 0.25, 0.05},
        {upper_lip_outer_mid, 0, 0.25, 0.05},
        {mouth_corner_left, 0, 0.1, 0}}},
      // Cheeks out 0.8 cm, lips pushed forward a little.
      {"cheekPuff", false,
       {{cheek_left, 0.8, 0, 0.6},
        {mouth_corner_left, 0.1, 0, 0.1},
        {upper_lip_outer_mid, 0, 0, 0.1},
        {lower_lip_outer_mid, 0, 0, 0.1}}},
      // --- eyelids ----------------------------------------------------------------------
      // Blink = 1 closes the 1 cm gap exactly (upper lid −0.85, lower lid +0.15).
      {"eyeBlink", true, {{upper_eyelid_left, 0, -0.85, 0.05}, {lower_eyelid_left, 0, 0.15, 0}}},
      {"eyeWide", true, {{upper_eyelid_left, 0, 0.35, 0}, {lower_eyelid_left, 0, -0.05, 0}}},
      {"eyeSquint", true,
       {{lower_eyelid_left, 0, 0.3, 0.05}, {upper_eyelid_left, 0, -0.1, 0}, {cheek_left, 0, 0.3, 0.1}}},
      // --- upper face (brows) -----------------------------------------------------------
      {"browDown", true, {{brow_inner_left, -0.15, -0.6, 0.05}, {brow_outer_left, 0, -0.3, 0}}},
      {"browInnerUp", false, {{brow_inner_left, -0.05, 0.8, 0}, {brow_outer_left, 0, 0.15, 0}}},
      {"browOuterUp", true, {{brow_outer_left, 0, 0.8, 0}, {brow_inner_left, 0, 0.15, 0}}},
  };
  return table;
}

// ---------------------------------------------------------------------------------------
// Corrective shapes (cm at both weights 1, added with w_a · w_b): what two channels do
// together that their sum does not. A sided row pairs the Left channels (or a centre channel
// with a Left one) and is mirrored onto the Right ones, its moves given for the left side;
// a centre row's moves are mirrored like a centre channel's. Sized to matter (a few mm)
// and to keep every distance physical: closed lips over an open jaw stay closed (the upper
// and lower inner lips move together), blink + squint meet instead of crossing.
struct CorrectiveRow {
  const char* a;  // a channel, or the stem of a Left / Right pair ("mouthSmile")
  const char* b;
  bool sided;
  std::vector<Move> moves;
};

const std::vector<CorrectiveRow>& corrective_table() {
  static const std::vector<CorrectiveRow> table = {
      // Lips sealed over an open jaw roll forward and sag with it; the corners come in.
      {"jawOpen", "mouthClose", false,
       {{upper_lip_inner_mid, 0, -0.2, 0.3},
        {lower_lip_inner_mid, 0, -0.2, 0.3},
        {upper_lip_inner_left, 0, -0.2, 0.25},
        {lower_lip_inner_left, 0, -0.2, 0.25},
        {upper_lip_outer_mid, 0, -0.15, 0.35},
        {lower_lip_outer_mid, 0, -0.25, 0.35},
        {mouth_corner_left, -0.35, -0.1, 0.1}}},
      // An open funnel: the lips part further and the corners come in more.
      {"jawOpen", "mouthFunnel", false,
       {{upper_lip_inner_mid, 0, 0.15, 0.1},
        {lower_lip_inner_mid, 0, -0.1, 0.1},
        {upper_lip_inner_left, -0.1, 0.1, 0.1},
        {lower_lip_inner_left, -0.1, -0.1, 0.1},
        {mouth_corner_left, -0.3, 0, 0.1}}},
      // An open jaw stretches the pucker: less forward, less narrow.
      {"jawOpen", "mouthPucker", false,
       {{upper_lip_outer_mid, 0, 0, -0.3},
        {lower_lip_outer_mid, 0, -0.1, -0.3},
        {upper_lip_inner_left, 0.1, 0, -0.2},
        {lower_lip_inner_left, 0.1, 0, -0.2},
        {mouth_corner_left, 0.4, 0, -0.1}}},
      // A smile over an open jaw: the corner is pulled out and down with the jaw.
      {"jawOpen", "mouthSmile", true, {{mouth_corner_left, 0.3, -0.3, -0.1}, {cheek_left, 0, -0.15, 0}}},
      // Smile and stretch both pull the corner out; together they do not add up.
      {"mouthSmile", "mouthStretch", true,
       {{mouth_corner_left, -0.35, 0.2, 0.1}, {lower_lip_inner_left, -0.05, 0.1, 0}}},
      // Blink + squint would cross the lids by 0.4 cm: they meet instead.
      {"eyeBlink", "eyeSquint", true, {{upper_eyelid_left, 0, 0.1, 0}, {lower_eyelid_left, 0, -0.3, -0.05}}},
      // Frontalis against corrugator: the inner brow is drawn in and up (the worried brow).
      {"browInnerUp", "browDown", true, {{brow_inner_left, -0.1, 0.25, 0.05}, {brow_outer_left, 0, -0.1, 0}}},
  };
  return table;
}

// ---------------------------------------------------------------------------------------
// The distances: 6 loss, 8 control (THESIS.md, Data), 4 brow heights for the upper face.
// d = (p_b − p_a)[axis], oriented so that every distance is positive at the neutral pose, or
// the length |p_b − p_a| (axis 'e') where the mesh measure is naturally one: across the mouth
// and along the face, not the gaps whose sign says the lips or lids have crossed.
struct DistanceRow {
  const char* name;
  L a, b;
  char axis;
  const char* role;
};
constexpr std::array<DistanceRow, 18> kDistances{{
    // loss: upper–lower lip at middle / right third / left third, corner to corner, eyelids
    {"lip_gap_mid", lower_lip_inner_mid, upper_lip_inner_mid, 'y', kRoleLoss},
    {"lip_gap_right", lower_lip_inner_right, upper_lip_inner_right, 'y', kRoleLoss},
    {"lip_gap_left", lower_lip_inner_left, upper_lip_inner_left, 'y', kRoleLoss},
    {"mouth_width", mouth_corner_right, mouth_corner_left, 'e', kRoleLoss},
    {"eyelid_gap_right", lower_eyelid_right, upper_eyelid_right, 'y', kRoleLoss},
    {"eyelid_gap_left", lower_eyelid_left, upper_eyelid_left, 'y', kRoleLoss},
    // control (ch. 5): inner lip vertical / horizontal (the inner contour meets at the
    // commissures, so horizontal is corner to corner), eyelids, upper-lip centre to each
    // corner, nose bridge to upper-lip centre, chin to lower-lip centre.
    {"inner_lip_vertical", lower_lip_inner_mid, upper_lip_inner_mid, 'y', kRoleControl},
    {"inner_lip_horizontal", mouth_corner_right, mouth_corner_left, 'e', kRoleControl},
    {"eyelid_right", lower_eyelid_right, upper_eyelid_right, 'y', kRoleControl},
    {"eyelid_left", lower_eyelid_left, upper_eyelid_left, 'y', kRoleControl},
    {"upper_lip_to_corner_right", mouth_corner_right, upper_lip_outer_mid, 'y', kRoleControl},
    {"upper_lip_to_corner_left", mouth_corner_left, upper_lip_outer_mid, 'y', kRoleControl},
    {"nose_bridge_to_upper_lip", upper_lip_outer_mid, nose_bridge, 'e', kRoleControl},
    {"chin_to_lower_lip", chin, lower_lip_outer_mid, 'e', kRoleControl},
    // control_upper (mograd's addition): brow height above the upper eyelid
    {"brow_inner_right", upper_eyelid_right, brow_inner_right, 'y', kRoleControlUpper},
    {"brow_outer_right", upper_eyelid_right, brow_outer_right, 'y', kRoleControlUpper},
    {"brow_inner_left", upper_eyelid_left, brow_inner_left, 'y', kRoleControlUpper},
    {"brow_outer_left", upper_eyelid_left, brow_outer_left, 'y', kRoleControlUpper},
}};

// A distance from the positions of its two landmarks.
double measured(const RigDistance& d, const double* a, const double* b) {
  if (d.axis != 'e') return b[axis_component(d.axis)] - a[axis_component(d.axis)];
  double s = 0.0;
  for (int ax = 0; ax < 3; ++ax) s += (b[ax] - a[ax]) * (b[ax] - a[ax]);
  return smoothed_length(s);
}

}  // namespace

// ---------------------------------------------------------------------------------------
const char* face_group_name(FaceGroup group) {
  switch (group) {
    case FaceGroup::eyelids: return "eyelids";
    case FaceGroup::upper_face: return "upper_face";
    case FaceGroup::lower_face: return "lower_face";
  }
  return "?";
}

FaceGroup parse_face_group(std::string_view name) {
  for (FaceGroup g : {FaceGroup::eyelids, FaceGroup::upper_face, FaceGroup::lower_face})
    if (name == face_group_name(g)) return g;
  fail("[rig] unknown face group '{}' (expected eyelids, upper_face or lower_face)", name);
}

FaceGroup default_channel_group(std::string_view channel) {
  for (const ChannelRow& row : kChannels)
    if (channel == row.name) return row.group;
  if (channel.starts_with("eye")) return FaceGroup::eyelids;
  if (channel.starts_with("brow")) return FaceGroup::upper_face;
  return FaceGroup::lower_face;
}

// ---------------------------------------------------------------------------------------
Rig::Rig(std::vector<std::string> channels, std::vector<FaceGroup> groups, std::vector<std::string> landmarks,
         Tensor neutral, Tensor deltas, std::vector<RigDistance> distances, std::vector<RigCorrective> correctives,
         Tensor corrective_deltas)
    : channels_(std::move(channels)),
      groups_(std::move(groups)),
      landmarks_(std::move(landmarks)),
      neutral_(std::move(neutral)),
      deltas_(std::move(deltas)),
      distances_(std::move(distances)),
      correctives_(std::move(correctives)),
      corrective_deltas_(std::move(corrective_deltas)) {
  if (!neutral_.defined() || neutral_.rank() != 2 || neutral_.size(1) != 3)
    fail("[rig] neutral must be [V, 3], got {}", neutral_.defined() ? neutral_.shape().str() : "undefined");
  if (!deltas_.defined() || deltas_.rank() != 3 || deltas_.size(2) != 3)
    fail("[rig] deltas must be [C, V, 3], got {}", deltas_.defined() ? deltas_.shape().str() : "undefined");
  if (neutral_.dtype() != Dtype::f32 || deltas_.dtype() != Dtype::f32)
    fail("[rig] neutral and deltas must be float32, got {} and {}", dtype_name(neutral_.dtype()),
         dtype_name(deltas_.dtype()));
  const std::int64_t V = neutral_.size(0), C = deltas_.size(0);
  if (deltas_.size(1) != V) fail("[rig] deltas {} do not match neutral {}", deltas_.shape().str(), neutral_.shape().str());
  if (static_cast<std::int64_t>(channels_.size()) != C)
    fail("[rig] {} channel names for {} blendshapes (deltas {})", channels_.size(), C, deltas_.shape().str());
  if (groups_.size() != channels_.size()) fail("[rig] {} groups for {} channels", groups_.size(), channels_.size());
  if (landmarks_.empty())
    for (std::int64_t v = 0; v < V; ++v) landmarks_.push_back(fmt::format("v{}", v));
  if (static_cast<std::int64_t>(landmarks_.size()) != V)
    fail("[rig] {} landmark names for {} vertices", landmarks_.size(), V);
  auto check_unique = [](const std::vector<std::string>& names, const char* what) {
    std::unordered_set<std::string> seen;
    for (const auto& n : names) {
      if (n.empty()) fail("[rig] empty {} name", what);
      if (!seen.insert(n).second) fail("[rig] duplicate {} name '{}'", what, n);
    }
  };
  check_unique(channels_, "channel");
  check_unique(landmarks_, "landmark");
  std::vector<std::string> dnames;
  for (const RigDistance& d : distances_) {
    if (d.vertex_a < 0 || d.vertex_a >= V || d.vertex_b < 0 || d.vertex_b >= V)
      fail("[rig] distance '{}' uses vertices {} and {}, the rig has {}", d.name, d.vertex_a, d.vertex_b, V);
    if (d.axis != 'e') axis_component(d.axis);
    if (d.role.empty()) fail("[rig] distance '{}' has no role", d.name);
    dnames.push_back(d.name);
  }
  check_unique(dnames, "distance");
  const auto K = static_cast<std::int64_t>(correctives_.size());
  if (K > 0 || corrective_deltas_.defined()) {
    if (!corrective_deltas_.defined() || !(corrective_deltas_.shape() == Shape{K, V, 3}) ||
        corrective_deltas_.dtype() != Dtype::f32)
      fail("[rig] corrective deltas must be float32 [{}, {}, 3] ({} correctives), got {}", K, V, K,
           corrective_deltas_.defined()
               ? fmt::format("{} {}", corrective_deltas_.shape().str(), dtype_name(corrective_deltas_.dtype()))
               : std::string("undefined"));
    for (std::int64_t k = 0; k < K; ++k) {
      const RigCorrective& c = correctives_[k];
      if (c.channel_a < 0 || c.channel_a >= C || c.channel_b < 0 || c.channel_b >= C || c.channel_a == c.channel_b)
        fail("[rig] corrective {} pairs channels {} and {}, expected two different channels in [0, {})", k, c.channel_a,
             c.channel_b, C);
    }
  }

  std::vector<std::int64_t> every(distances_.size());
  for (std::size_t k = 0; k < every.size(); ++k) every[k] = static_cast<std::int64_t>(k);
  all_distances_ = DistanceMap(neutral_, deltas_, correctives_, corrective_deltas_, distances_, every);
  neutral_linearisation_ = all_distances_.linearisation_at(Tensor::zeros({C}));
}

Rig Rig::from_data(const RigData& data, std::vector<std::string> channels, std::vector<std::string> landmarks) {
  std::vector<FaceGroup> groups;
  for (const auto& c : channels) groups.push_back(default_channel_group(c));
  return Rig(std::move(channels), std::move(groups), std::move(landmarks), data.neutral.defined() ? data.neutral.clone() : Tensor(),
             data.deltas.defined() ? data.deltas.clone() : Tensor(), data.distances, data.correctives,
             data.corrective_deltas.defined() ? data.corrective_deltas.clone() : Tensor());
}

RigData Rig::to_data() const {
  return RigData{neutral_.clone(), deltas_.clone(), distances_, correctives_,
                 corrective_deltas_.defined() ? corrective_deltas_.clone() : Tensor()};
}

Rig Rig::select_channels(const std::vector<std::string>& channels) const {
  const std::int64_t V = num_landmarks(), C = static_cast<std::int64_t>(channels.size());
  Tensor deltas = Tensor::empty({C, V, 3});
  std::vector<FaceGroup> groups;
  const float* src = deltas_.data<float>();
  float* dst = deltas.data<float>();
  std::vector<std::int64_t> new_index(channels_.size(), -1);
  for (std::int64_t i = 0; i < C; ++i) {
    const std::int64_t c = channel_index(channels[i]);
    std::copy(src + c * V * 3, src + (c + 1) * V * 3, dst + i * V * 3);
    groups.push_back(groups_[c]);
    new_index[c] = i;
  }
  KeptCorrectives kept = keep_correctives(correctives_, new_index);
  Tensor corrective_deltas = kept.rows.empty() ? Tensor() : index_select(corrective_deltas_, 0, kept.rows);
  return Rig(channels, std::move(groups), landmarks_, neutral_.clone(), std::move(deltas), distances_,
             std::move(kept.correctives), std::move(corrective_deltas));
}

FaceGroup Rig::channel_group(std::int64_t c) const {
  if (c < 0 || c >= num_channels()) fail("[rig] channel {} out of range [0, {})", c, num_channels());
  return groups_[c];
}

bool Rig::has_channel(std::string_view name) const {
  for (const auto& c : channels_)
    if (c == name) return true;
  return false;
}

std::int64_t Rig::channel_index(std::string_view name) const {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    if (channels_[i] == name) return static_cast<std::int64_t>(i);
  fail("[rig] no channel named '{}'", name);
}

std::vector<std::int64_t> Rig::channels_in(FaceGroup group) const {
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < groups_.size(); ++i)
    if (groups_[i] == group) out.push_back(static_cast<std::int64_t>(i));
  return out;
}

std::int64_t Rig::landmark_index(std::string_view name) const {
  for (std::size_t i = 0; i < landmarks_.size(); ++i)
    if (landmarks_[i] == name) return static_cast<std::int64_t>(i);
  fail("[rig] no landmark named '{}'", name);
}

Tensor Rig::landmark_positions(const Tensor& weights) const {
  const std::int64_t C = num_channels(), V = num_landmarks();
  const bool single = weights.rank() == 1;
  if (!(weights.rank() == 1 || weights.rank() == 2) || weights.size(-1) != C)
    fail("[rig] landmark_positions expects weights [C] or [T, C] with C = {}, got {}", C, weights.shape().str());
  const Tensor w = single ? weights.reshape({1, C}) : weights;
  const Tensor basis = deltas_.reshape({C, V * 3}).to(weights.dtype());
  Tensor p = add(matmul(w, basis), neutral_.reshape({V * 3}).to(weights.dtype()));
  if (!correctives_.empty()) {
    std::vector<std::int64_t> first, second;
    for (const RigCorrective& c : correctives_) {
      first.push_back(c.channel_a);
      second.push_back(c.channel_b);
    }
    const Tensor pairs = mul(index_select(w, 1, first), index_select(w, 1, second));
    const auto K = static_cast<std::int64_t>(correctives_.size());
    p = add(p, matmul(pairs, corrective_deltas_.reshape({K, V * 3}).to(weights.dtype())));
  }
  return single ? p.reshape({V, 3}) : p.reshape({w.size(0), V, 3});
}

std::int64_t Rig::distance_index(std::string_view name) const {
  for (std::size_t i = 0; i < distances_.size(); ++i)
    if (distances_[i].name == name) return static_cast<std::int64_t>(i);
  fail("[rig] no distance named '{}'", name);
}

std::vector<std::int64_t> Rig::distance_indices(std::string_view role) const {
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < distances_.size(); ++i)
    if (distances_[i].role == role) out.push_back(static_cast<std::int64_t>(i));
  return out;
}

FaceGroup Rig::distance_group(std::int64_t d) const {
  if (d < 0 || d >= num_distances()) fail("[rig] distance {} out of range [0, {})", d, num_distances());
  if (distances_[d].role == kRoleControlUpper) return FaceGroup::upper_face;
  const std::int64_t D = num_distances();
  const float* a = neutral_linearisation_.a.data<float>();
  std::array<double, 3> mass{};
  for (std::int64_t c = 0; c < num_channels(); ++c) mass[static_cast<int>(groups_[c])] += std::abs(a[c * D + d]);
  int best = static_cast<int>(FaceGroup::lower_face);
  for (int g = 0; g < 3; ++g)
    if (mass[g] > mass[best]) best = g;
  return static_cast<FaceGroup>(best);
}

std::vector<std::int64_t> Rig::control_indices(FaceGroup group) const {
  std::vector<std::int64_t> out;
  for (std::int64_t d = 0; d < num_distances(); ++d) {
    const std::string& role = distances_[d].role;
    if ((role == kRoleControl || role == kRoleControlUpper) && distance_group(d) == group) out.push_back(d);
  }
  return out;
}

Tensor Rig::distances(const Tensor& weights) const {
  if (!(weights.rank() == 1 || weights.rank() == 2) || weights.size(-1) != num_channels())
    fail("[rig] distances expects weights [C] or [T, C] with C = {}, got {}", num_channels(), weights.shape().str());
  return all_distances_(weights);
}

Var Rig::distances(const Var& weights) const {
  if (weights.rank() != 2 || weights.size(1) != num_channels())
    fail("[rig] distances expects weights [T, C] with C = {}, got {}", num_channels(), weights.shape().str());
  return all_distances_(weights);
}

DistanceMap Rig::distance_map(const std::vector<std::int64_t>& which) const { return all_distances_.select(which); }

DistanceMap Rig::distance_map(std::string_view role) const { return distance_map(distance_indices(role)); }

Tensor Rig::distances_from_landmarks(const Tensor& positions) const {
  const std::int64_t V = num_landmarks(), D = num_distances();
  const bool single = positions.rank() == 2;
  if (!(positions.rank() == 2 || positions.rank() == 3) || positions.size(-1) != 3 || positions.size(-2) != V)
    fail("[rig] distances_from_landmarks expects [V, 3] or [T, V, 3] with V = {}, got {}", V,
         positions.shape().str());
  const std::int64_t T = single ? 1 : positions.size(0);
  const std::vector<double> p = positions.to_vector();
  std::vector<double> out(T * D);
  for (std::int64_t t = 0; t < T; ++t)
    for (std::int64_t k = 0; k < D; ++k) {
      const RigDistance& d = distances_[k];
      out[t * D + k] = measured(d, &p[(t * V + d.vertex_a) * 3], &p[(t * V + d.vertex_b) * 3]);
    }
  return single ? Tensor::from(out, {D}, positions.dtype()) : Tensor::from(out, {T, D}, positions.dtype());
}

// ---------------------------------------------------------------------------------------
Rig standard_rig() {
  const std::int64_t C = kChannels.size(), V = kNumLandmarks;
  std::vector<std::string> channels, landmarks;
  std::vector<FaceGroup> groups;
  for (const ChannelRow& row : kChannels) {
    channels.emplace_back(row.name);
    groups.push_back(row.group);
  }
  std::vector<double> neutral;
  for (const LandmarkRow& row : kLandmarks) {
    landmarks.emplace_back(row.name);
    neutral.insert(neutral.end(), {row.x, row.y, row.z});
  }

  auto channel_of = [&](const std::string& name) -> std::int64_t {
    for (std::int64_t c = 0; c < C; ++c)
      if (channels[c] == name) return c;
    fail("[rig] the delta table names '{}', which is not one of the 34 channels", name);
  };
  // The moves of one shape into row `row` of a [rows, V, 3] table: a centre shape's left
  // moves mirrored onto the right (it may not move a centre landmark sideways); a sided
  // shape's into `left` as given and into `right` mirrored.
  auto put = [&](std::vector<double>& table, std::int64_t row, L l, double dx, double dy, double dz) {
    double* p = &table[(row * V + l) * 3];
    p[0] += dx;
    p[1] += dy;
    p[2] += dz;
  };
  auto put_centre = [&](std::vector<double>& table, std::int64_t row, const std::vector<Move>& moves, const char* name) {
    for (const Move& m : moves) {
      if (!is_centre(m.landmark) && kLandmarks[m.landmark].x < 0)
        fail("[rig] centre shape '{}' lists a right-side landmark; give the left one", name);
      put(table, row, m.landmark, m.dx, m.dy, m.dz);
      if (!is_centre(m.landmark)) put(table, row, kLandmarks[m.landmark].mirror, -m.dx, m.dy, m.dz);
      else if (m.dx != 0.0) fail("[rig] centre shape '{}' moves a centre landmark sideways", name);
    }
  };
  auto put_sided = [&](std::vector<double>& table, std::int64_t left, std::int64_t right, const std::vector<Move>& moves) {
    for (const Move& m : moves) {
      put(table, left, m.landmark, m.dx, m.dy, m.dz);
      put(table, right, kLandmarks[m.landmark].mirror, -m.dx, m.dy, m.dz);
    }
  };

  std::vector<double> deltas(C * V * 3, 0.0);
  std::vector<bool> defined(C, false);
  for (const DeltaRow& row : delta_table()) {
    if (row.pair) {
      const std::int64_t left = channel_of(std::string(row.name) + "Left");
      const std::int64_t right = channel_of(std::string(row.name) + "Right");
      put_sided(deltas, left, right, row.moves);
      defined[left] = defined[right] = true;
    } else {
      const std::int64_t c = channel_of(row.name);
      put_centre(deltas, c, row.moves, row.name);
      defined[c] = true;
    }
  }
  for (std::int64_t c = 0; c < C; ++c)
    if (!defined[c]) fail("[rig] channel '{}' has no displacements", channels[c]);

  // A sided corrective's channel on one side: the channel itself when it has no side.
  auto sided_channel = [&](const char* name, const char* side) {
    return std::ranges::find(channels, name) != channels.end() ? channel_of(name) : channel_of(std::string(name) + side);
  };
  std::vector<RigCorrective> correctives;
  std::vector<double> corrective_deltas;
  for (const CorrectiveRow& row : corrective_table()) {
    const auto k = static_cast<std::int64_t>(correctives.size());
    corrective_deltas.resize(static_cast<std::size_t>((k + (row.sided ? 2 : 1)) * V * 3), 0.0);
    if (row.sided) {
      correctives.push_back({sided_channel(row.a, "Left"), sided_channel(row.b, "Left")});
      correctives.push_back({sided_channel(row.a, "Right"), sided_channel(row.b, "Right")});
      put_sided(corrective_deltas, k, k + 1, row.moves);
    } else {
      correctives.push_back({channel_of(row.a), channel_of(row.b)});
      put_centre(corrective_deltas, k, row.moves, row.a);
    }
  }
  const auto K = static_cast<std::int64_t>(correctives.size());

  std::vector<RigDistance> distances;
  for (const DistanceRow& row : kDistances) distances.push_back({row.name, row.a, row.b, row.axis, row.role});

  return Rig(std::move(channels), std::move(groups), std::move(landmarks), Tensor::from(neutral, {V, 3}),
             Tensor::from(deltas, {C, V, 3}), std::move(distances), std::move(correctives),
             Tensor::from(corrective_deltas, {K, V, 3}));
}

}  // namespace mograd
