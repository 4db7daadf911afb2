// The built-in face rig: channels and groups, plausible displacements and correctives, and
// the distances (nonlinear in the weights) checked against the landmark computation and
// finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "autograd/engine.h"
#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "train/face/rig.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

const Rig& rig() {
  static const Rig r = standard_rig();
  return r;
}

// Weights [C] with the named channels set, all others 0.
Tensor pose(std::initializer_list<std::pair<const char*, double>> set) {
  std::vector<double> w(rig().num_channels(), 0.0);
  for (const auto& [name, value] : set) w[rig().channel_index(name)] = value;
  return Tensor::from(w, {rig().num_channels()});
}

double dist(const Tensor& weights, const char* name) {
  return rig().distances(weights).at({rig().distance_index(name)});
}

double landmark(const Tensor& weights, const char* name, int axis) {
  return rig().landmark_positions(weights).at({rig().landmark_index(name), axis});
}

TEST(Rig, ThirtyFourUniqueArkitNamesEachWithAGroup) {
  const Rig& r = rig();
  ASSERT_EQ(r.num_channels(), 34);
  std::set<std::string> names(r.channel_names().begin(), r.channel_names().end());
  EXPECT_EQ(names.size(), 34u);
  // Spot-check ARKit spelling.
  for (const char* n : {"jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthSmileLeft", "mouthRollLower",
                        "mouthShrugUpper", "mouthPressRight", "mouthLowerDownLeft", "mouthUpperUpRight",
                        "eyeBlinkLeft", "eyeBlinkRight", "eyeWideLeft", "eyeSquintRight", "browDownLeft",
                        "browInnerUp", "browOuterUpRight", "cheekPuff"})
    EXPECT_TRUE(r.has_channel(n)) << n;
  ASSERT_EQ(r.channel_groups().size(), 34u);
  EXPECT_EQ(r.channels_in(FaceGroup::lower_face).size(), 23u);
  EXPECT_EQ(r.channels_in(FaceGroup::eyelids).size(), 6u);
  EXPECT_EQ(r.channels_in(FaceGroup::upper_face).size(), 5u);
  for (std::int64_t c = 0; c < r.num_channels(); ++c) {
    const std::string& n = r.channel_names()[c];
    const FaceGroup g = r.channel_group(c);
    if (n.starts_with("eye")) EXPECT_EQ(g, FaceGroup::eyelids) << n;
    else if (n.starts_with("brow")) EXPECT_EQ(g, FaceGroup::upper_face) << n;
    else EXPECT_EQ(g, FaceGroup::lower_face) << n;
    EXPECT_EQ(default_channel_group(n), g) << n;
    EXPECT_EQ(parse_face_group(face_group_name(g)), g);
  }
  EXPECT_NE(error_of([] { parse_face_group("cheeks"); }).find("unknown face group"), std::string::npos);
}

TEST(Rig, EveryChannelMovesSomethingAndWeightsStayCentimetreSized) {
  const Rig& r = rig();
  EXPECT_GE(r.num_landmarks(), 16);
  EXPECT_LE(r.num_landmarks(), 24);
  const std::int64_t C = r.num_channels(), V = r.num_landmarks();
  const std::vector<double> d = r.deltas().to_vector();
  for (std::int64_t c = 0; c < C; ++c) {
    double biggest = 0.0;
    for (std::int64_t i = 0; i < V * 3; ++i) biggest = std::max(biggest, std::abs(d[c * V * 3 + i]));
    EXPECT_GT(biggest, 0.05) << r.channel_names()[c];  // visible
    EXPECT_LT(biggest, 2.5) << r.channel_names()[c];   // no more than a jaw's travel
  }
}

TEST(Rig, LeftAndRightAreMirrorImages) {
  const Rig& r = rig();
  const Tensor n = r.neutral();
  auto mirror_name = [](std::string s) {
    for (auto [from, to] : {std::pair{"left", "right"}, std::pair{"right", "left"}, std::pair{"Left", "Right"},
                            std::pair{"Right", "Left"}}) {
      const auto at = s.rfind(from);
      if (at != std::string::npos && at + std::string(from).size() == s.size()) return s.substr(0, at) + to;
    }
    return s;
  };
  for (std::int64_t v = 0; v < r.num_landmarks(); ++v) {
    const std::int64_t m = r.landmark_index(mirror_name(r.landmark_names()[v]));
    EXPECT_DOUBLE_EQ(n.at({v, 0}), -n.at({m, 0})) << r.landmark_names()[v];
    EXPECT_DOUBLE_EQ(n.at({v, 1}), n.at({m, 1}));
    EXPECT_DOUBLE_EQ(n.at({v, 2}), n.at({m, 2}));
    for (std::int64_t c = 0; c < r.num_channels(); ++c) {
      const std::int64_t mc = r.channel_index(mirror_name(r.channel_names()[c]));
      const Tensor& d = r.deltas();
      EXPECT_DOUBLE_EQ(d.at({c, v, 0}), -d.at({mc, m, 0})) << r.channel_names()[c] << " " << r.landmark_names()[v];
      EXPECT_DOUBLE_EQ(d.at({c, v, 1}), d.at({mc, m, 1}));
      EXPECT_DOUBLE_EQ(d.at({c, v, 2}), d.at({mc, m, 2}));
    }
  }
}

TEST(Rig, DistancesEqualTheLandmarkComputation) {
  const Rig& r = rig();
  const std::int64_t T = 50, C = r.num_channels(), D = r.num_distances();
  for (Dtype dt : {Dtype::f32, Dtype::f64}) {
    const Tensor w = random_tensor({T, C}, 7, 0.0, 1.0, dt);
    const Tensor d = r.distances(w);
    ASSERT_EQ(d.shape(), Shape({T, D}));
    EXPECT_EQ(d.dtype(), dt);
    const Tensor positions = r.landmark_positions(w);
    ASSERT_EQ(positions.shape(), Shape({T, r.num_landmarks(), 3}));
    const Tensor reference = r.distances_from_landmarks(positions);
    EXPECT_LT(max_abs_diff(d, reference), dt == Dtype::f32 ? 1e-4 : 1e-6);
    // One frame at a time, too, and the differentiable form.
    const Tensor w0 = w.narrow_rows(3, 4).reshape({C});
    EXPECT_LT(max_abs_diff(r.distances(w0), r.distances_from_landmarks(r.landmark_positions(w0))),
              dt == Dtype::f32 ? 1e-4 : 1e-6);
    EXPECT_LT(max_abs_diff(r.distances(Var(w)).value(), d), dt == Dtype::f32 ? 1e-6 : 1e-12);
  }
  // Neutral: the linearisation's d0, and its Jacobian is the gradient there.
  const Tensor zero = Tensor::zeros({C});
  EXPECT_LT(max_abs_diff(r.distances(zero), r.neutral_linearisation().d0), 1e-6);
  EXPECT_EQ(r.neutral_linearisation().a.shape(), Shape({C, D}));
  for (std::int64_t k = 0; k < D; ++k) {
    Var w(Tensor::zeros({1, C}, Dtype::f64), true);
    backward(sum(slice(r.distances(w), 1, k, k + 1)));
    for (std::int64_t c = 0; c < C; ++c)
      EXPECT_NEAR(w.grad().value().at({0, c}), r.neutral_linearisation().a.at({c, k}), 1e-6)
          << r.distance_definitions()[k].name << " " << r.channel_names()[c];
  }
}

// First and second derivatives of the distances in float64 against finite differences, at
// poses where every corrective and Euclidean length is in play (the WGAN-GP penalty
// differentiates the critic's gradient, which runs through these).
TEST(Rig, DistancesAreDifferentiableToSecondOrder) {
  const Rig& r = rig();
  const VarFunction f = [&](const std::vector<Var>& in) { return r.distances(in[0]); };
  const Tensor w = random_tensor({2, r.num_channels()}, 21, 0.0, 1.0, Dtype::f64);
  const GradcheckResult first = gradcheck(f, {w});
  EXPECT_TRUE(first.pass) << first.detail;
  Generator gen(4);
  const GradcheckResult second = gradgradcheck(f, {w}, gen);
  EXPECT_TRUE(second.pass) << second.detail;
}

// What the linear rig could not do. A corrective pair: jawOpen and mouthClose together move
// the face by more than their sum; and a Euclidean distance sees the mouth slide sideways,
// which its vertical projection does not.
TEST(Rig, DistancesAreNotLinearInTheWeights) {
  const Rig& r = rig();
  const Tensor n = pose({}), jaw = pose({{"jawOpen", 1.0}}), close = pose({{"mouthClose", 1.0}});
  const Tensor both = pose({{"jawOpen", 1.0}, {"mouthClose", 1.0}});
  const Tensor d0 = r.distances(n);
  const Tensor sum_of_parts = add(sub(r.distances(jaw), d0), sub(r.distances(close), d0));
  const Tensor together = sub(r.distances(both), d0);
  const std::int64_t width = r.distance_index("mouth_width");
  EXPECT_LT(together.at({width}), sum_of_parts.at({width}) - 0.3);  // the corrective brings the corners in
  // The sealed lips stay sealed: the corrective moves both lips together.
  EXPECT_NEAR(dist(both, "lip_gap_mid"), 0.0, 0.02);

  const Tensor sideways = pose({{"mouthLeft", 1.0}});
  const RigDistance& nose = r.distance_definitions()[r.distance_index("nose_bridge_to_upper_lip")];
  ASSERT_EQ(nose.axis, 'e');
  EXPECT_GT(dist(sideways, "nose_bridge_to_upper_lip"), dist(n, "nose_bridge_to_upper_lip") + 0.04);
  const auto vertical = [&](const Tensor& w) {
    return landmark(w, "nose_bridge", 1) - landmark(w, "upper_lip_outer_mid", 1);
  };
  EXPECT_NEAR(vertical(sideways), vertical(n), 1e-6);  // the old 'y' distance: unchanged
}

// Each corrective matters (a few mm at both weights 1) and keeps the face physical there:
// no gap crosses, no Euclidean length collapses.
TEST(Rig, CorrectivesAreMillimetreSizedAndKeepDistancesPhysical) {
  const Rig& r = rig();
  ASSERT_EQ(r.correctives().size(), 11u);
  const std::int64_t V = r.num_landmarks();
  const std::vector<double> cd = r.corrective_deltas().to_vector();
  for (std::size_t k = 0; k < r.correctives().size(); ++k) {
    const auto [a, b] = r.correctives()[k];
    const std::string name = r.channel_names()[a] + " x " + r.channel_names()[b];
    double biggest = 0.0;
    for (std::int64_t i = 0; i < V * 3; ++i) biggest = std::max(biggest, std::abs(cd[k * V * 3 + i]));
    EXPECT_GE(biggest, 0.1) << name;
    EXPECT_LE(biggest, 0.5) << name;
    std::vector<double> w(r.num_channels(), 0.0);
    w[a] = w[b] = 1.0;
    const Tensor d = r.distances(Tensor::from(w, {r.num_channels()}));
    for (std::int64_t j = 0; j < r.num_distances(); ++j) {
      const RigDistance& def = r.distance_definitions()[j];
      EXPECT_GE(d.at({j}), def.axis == 'e' ? 1.0 : -0.02) << name << ": " << def.name;
    }
  }
  // Blink + squint would cross the lids by 4 mm without their corrective; they meet.
  EXPECT_NEAR(dist(pose({{"eyeBlinkLeft", 1.0}, {"eyeSquintLeft", 1.0}}), "eyelid_gap_left"), 0.0, 0.02);
}

TEST(Rig, JawOpenLowersChinAndLowerLipByOneAndAHalfToTwoCentimetres) {
  const Tensor neutral = pose({});
  const Tensor open = pose({{"jawOpen", 1.0}});
  for (const char* l : {"chin", "lower_lip_inner_mid", "lower_lip_outer_mid"}) {
    const double drop = landmark(neutral, l, 1) - landmark(open, l, 1);
    EXPECT_GE(drop, 1.5) << l;
    EXPECT_LE(drop, 2.0) << l;
  }
  EXPECT_NEAR(landmark(open, "upper_lip_inner_mid", 1), landmark(neutral, "upper_lip_inner_mid", 1), 1e-6);
  // The mouth opens by the same amount.
  EXPECT_GE(dist(open, "lip_gap_mid") - dist(neutral, "lip_gap_mid"), 1.5);
  EXPECT_GT(dist(open, "lip_gap_left"), 1.4);
  EXPECT_NEAR(dist(open, "lip_gap_left"), dist(open, "lip_gap_right"), 1e-6);
}

TEST(Rig, EyeBlinkClosesTheCentimetreEyelidGap) {
  const Tensor neutral = pose({});
  for (const char* side : {"left", "right"}) {
    const std::string gap = std::string("eyelid_gap_") + side;
    EXPECT_NEAR(dist(neutral, gap.c_str()), 1.0, 0.2) << side;
  }
  const Tensor left = pose({{"eyeBlinkLeft", 1.0}});
  EXPECT_NEAR(dist(left, "eyelid_gap_left"), 0.0, 0.02);
  EXPECT_NEAR(dist(left, "eyelid_gap_right"), 1.0, 0.2);  // the other eye stays open
  const Tensor both = pose({{"eyeBlinkLeft", 1.0}, {"eyeBlinkRight", 1.0}});
  EXPECT_NEAR(dist(both, "eyelid_gap_left"), 0.0, 0.02);
  EXPECT_NEAR(dist(both, "eyelid_gap_right"), 0.0, 0.02);
  EXPECT_NEAR(dist(both, "eyelid_left"), 0.0, 0.02);  // the control twin
  // Half a blink, half the gap; eyeWide opens further, eyeSquint narrows.
  EXPECT_NEAR(dist(pose({{"eyeBlinkRight", 0.5}}), "eyelid_gap_right"), 0.5, 0.05);
  EXPECT_GT(dist(pose({{"eyeWideLeft", 1.0}}), "eyelid_gap_left"), 1.2);
  const double squint = dist(pose({{"eyeSquintLeft", 1.0}}), "eyelid_gap_left");
  EXPECT_GT(squint, 0.3);
  EXPECT_LT(squint, 0.9);
}

TEST(Rig, BilabialClosureIsReachable) {
  const char* gaps[] = {"lip_gap_mid", "lip_gap_left", "lip_gap_right"};
  const Tensor neutral = pose({});
  for (const char* g : gaps) {
    EXPECT_GT(dist(neutral, g), 0.05) << g;  // relaxed lips, just apart
    EXPECT_LT(dist(neutral, g), 0.5) << g;
  }
  // m / b / p: both sides pressed.
  const Tensor press = pose({{"mouthPressLeft", 1.0}, {"mouthPressRight", 1.0}});
  for (const char* g : gaps) EXPECT_NEAR(dist(press, g), 0.0, 0.03) << g;
  // Lips closed over an open jaw (mouthClose follows jawOpen, ARKit style).
  for (double jaw : {0.0, 0.2, 0.5, 1.0}) {
    const Tensor open = pose({{"jawOpen", jaw}});
    // The mouthClose weight that closes the middle: the gap is affine in mouthClose at a
    // given jaw (its corrective with jawOpen is a product), so its slope there gives it.
    const Tensor a = rig().distance_map().linearisation_at(open).a;
    const double need = dist(open, "lip_gap_mid") / -a.at({rig().channel_index("mouthClose"), rig().distance_index("lip_gap_mid")});
    EXPECT_GE(need, 0.0);
    EXPECT_LE(need, 1.0 + 1e-6);
    EXPECT_LE(need, jaw + 0.15);
    const Tensor closed = pose({{"jawOpen", jaw}, {"mouthClose", need}});
    for (const char* g : gaps) EXPECT_NEAR(dist(closed, g), 0.0, 0.05) << g << " jaw " << jaw;
  }
  // Both lips rolled in also seal the middle.
  EXPECT_NEAR(dist(pose({{"mouthRollLower", 1.0}, {"mouthRollUpper", 1.0}}), "lip_gap_mid"), 0.0, 0.05);
}

TEST(Rig, LossAndControlDistancesHaveTheThesisMeanings) {
  const Rig& r = rig();
  const auto loss = r.distance_indices(kRoleLoss);
  const auto control = r.distance_indices(kRoleControl);
  const auto upper = r.distance_indices(kRoleControlUpper);
  ASSERT_EQ(loss.size(), 6u);
  ASSERT_EQ(control.size(), 8u);
  ASSERT_EQ(upper.size(), 4u);
  EXPECT_EQ(r.num_distances(), 18);
  auto names = [&](const std::vector<std::int64_t>& idx) {
    std::vector<std::string> out;
    for (auto i : idx) out.push_back(r.distance_definitions()[i].name);
    return out;
  };
  EXPECT_EQ(names(loss), (std::vector<std::string>{"lip_gap_mid", "lip_gap_right", "lip_gap_left", "mouth_width",
                                                   "eyelid_gap_right", "eyelid_gap_left"}));
  EXPECT_EQ(names(control),
            (std::vector<std::string>{"inner_lip_vertical", "inner_lip_horizontal", "eyelid_right", "eyelid_left",
                                      "upper_lip_to_corner_right", "upper_lip_to_corner_left",
                                      "nose_bridge_to_upper_lip", "chin_to_lower_lip"}));
  EXPECT_EQ(names(upper), (std::vector<std::string>{"brow_inner_right", "brow_outer_right", "brow_inner_left",
                                                    "brow_outer_left"}));
  // All positive at neutral; Euclidean across the mouth and along the face, the gaps
  // (whose sign says the lips or lids crossed) and brow heights vertical.
  const Tensor d0 = r.distances(pose({}));
  std::vector<std::string> euclidean;
  for (std::int64_t k = 0; k < r.num_distances(); ++k) {
    const RigDistance& d = r.distance_definitions()[k];
    EXPECT_GT(d0.at({k}), 0.0) << d.name;
    EXPECT_TRUE(d.axis == 'y' || d.axis == 'e') << d.name;
    if (d.axis == 'e') euclidean.push_back(d.name);
  }
  EXPECT_EQ(euclidean, (std::vector<std::string>{"mouth_width", "inner_lip_horizontal", "nose_bridge_to_upper_lip",
                                                 "chin_to_lower_lip"}));
  // The ch. 5 split of the controls: 6 lower face, 2 eyelids, 4 upper face.
  EXPECT_EQ(names(r.control_indices(FaceGroup::lower_face)),
            (std::vector<std::string>{"inner_lip_vertical", "inner_lip_horizontal", "upper_lip_to_corner_right",
                                      "upper_lip_to_corner_left", "nose_bridge_to_upper_lip", "chin_to_lower_lip"}));
  EXPECT_EQ(names(r.control_indices(FaceGroup::eyelids)), (std::vector<std::string>{"eyelid_right", "eyelid_left"}));
  EXPECT_EQ(r.control_indices(FaceGroup::upper_face), upper);

  // Meanings, by the channels that should move them.
  const Tensor n = pose({});
  EXPECT_GT(dist(pose({{"jawOpen", 1.0}}), "inner_lip_vertical"), dist(n, "inner_lip_vertical") + 1.0);
  EXPECT_LT(dist(pose({{"mouthPucker", 1.0}}), "mouth_width"), dist(n, "mouth_width") - 1.5);
  EXPECT_GT(dist(pose({{"mouthStretchLeft", 1.0}, {"mouthStretchRight", 1.0}}), "inner_lip_horizontal"),
            dist(n, "inner_lip_horizontal") + 1.0);
  // A smile raises the corner towards the upper-lip centre; a frown lowers it.
  EXPECT_LT(dist(pose({{"mouthSmileLeft", 1.0}}), "upper_lip_to_corner_left"), dist(n, "upper_lip_to_corner_left") - 0.5);
  EXPECT_NEAR(dist(pose({{"mouthSmileLeft", 1.0}}), "upper_lip_to_corner_right"), dist(n, "upper_lip_to_corner_right"),
              0.1);
  EXPECT_GT(dist(pose({{"mouthFrownRight", 1.0}}), "upper_lip_to_corner_right"), dist(n, "upper_lip_to_corner_right") + 0.4);
  EXPECT_LT(dist(pose({{"mouthUpperUpLeft", 1.0}, {"mouthUpperUpRight", 1.0}}), "nose_bridge_to_upper_lip"),
            dist(n, "nose_bridge_to_upper_lip") - 0.3);
  EXPECT_LT(dist(pose({{"mouthShrugLower", 1.0}}), "chin_to_lower_lip"), dist(n, "chin_to_lower_lip") - 0.2);
  EXPECT_GT(dist(pose({{"jawOpen", 1.0}}), "chin_to_lower_lip"), dist(n, "chin_to_lower_lip"));  // chin travels further
  // Brows: up raises, down lowers, per side.
  EXPECT_GT(dist(pose({{"browInnerUp", 1.0}}), "brow_inner_left"), dist(n, "brow_inner_left") + 0.5);
  EXPECT_GT(dist(pose({{"browInnerUp", 1.0}}), "brow_inner_right"), dist(n, "brow_inner_right") + 0.5);
  EXPECT_GT(dist(pose({{"browOuterUpRight", 1.0}}), "brow_outer_right"), dist(n, "brow_outer_right") + 0.5);
  EXPECT_NEAR(dist(pose({{"browOuterUpRight", 1.0}}), "brow_outer_left"), dist(n, "brow_outer_left"), 1e-6);
  EXPECT_LT(dist(pose({{"browDownLeft", 1.0}}), "brow_inner_left"), dist(n, "brow_inner_left") - 0.4);
  // Each loss distance moves with its own group's channels only, at any pose (so also
  // through the correctives): a random face measures the same with the other groups at 0.
  // The ch. 5 L_distance of a group relies on it (regressor_training.cpp).
  const Tensor face = random_tensor({r.num_channels()}, 17, 0.0, 1.0, Dtype::f32);
  for (auto k : loss) {
    Tensor own = face.clone();
    for (std::int64_t c = 0; c < r.num_channels(); ++c)
      if (r.channel_group(c) != r.distance_group(k)) own.data<float>()[c] = 0.0f;
    EXPECT_NEAR(r.distances(face).at({k}), r.distances(own).at({k}), 1e-6) << r.distance_definitions()[k].name;
  }
}

TEST(Rig, RigDataRoundTrip) {
  const Rig& r = rig();
  const RigData data = r.to_data();
  EXPECT_EQ(data.neutral.shape(), Shape({r.num_landmarks(), 3}));
  EXPECT_EQ(data.deltas.shape(), Shape({r.num_channels(), r.num_landmarks(), 3}));
  EXPECT_FALSE(data.neutral.shares_storage(r.neutral()));
  ASSERT_EQ(data.distances.size(), 18u);

  const Rig back = Rig::from_data(data, r.channel_names(), r.landmark_names());
  EXPECT_EQ(back.channel_names(), r.channel_names());
  EXPECT_EQ(back.channel_groups(), r.channel_groups());
  EXPECT_EQ(back.landmark_names(), r.landmark_names());
  EXPECT_EQ(max_abs_diff(back.neutral(), r.neutral()), 0.0);
  EXPECT_EQ(max_abs_diff(back.deltas(), r.deltas()), 0.0);
  ASSERT_EQ(back.num_distances(), r.num_distances());
  for (std::int64_t k = 0; k < r.num_distances(); ++k) {
    const RigDistance &x = back.distance_definitions()[k], &y = r.distance_definitions()[k];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.vertex_a, y.vertex_a);
    EXPECT_EQ(x.vertex_b, y.vertex_b);
    EXPECT_EQ(x.axis, y.axis);
    EXPECT_EQ(x.role, y.role);
  }
  ASSERT_EQ(back.correctives().size(), r.correctives().size());
  for (std::size_t k = 0; k < r.correctives().size(); ++k) {
    EXPECT_EQ(back.correctives()[k].channel_a, r.correctives()[k].channel_a);
    EXPECT_EQ(back.correctives()[k].channel_b, r.correctives()[k].channel_b);
  }
  EXPECT_EQ(max_abs_diff(back.corrective_deltas(), r.corrective_deltas()), 0.0);
  const Tensor w = random_tensor({5, r.num_channels()}, 3, 0.0, 1.0, Dtype::f32);
  EXPECT_EQ(max_abs_diff(back.distances(w), r.distances(w)), 0.0);

  // Without landmark names the vertices are numbered.
  const Rig unnamed = Rig::from_data(data, r.channel_names());
  EXPECT_EQ(unnamed.landmark_names()[0], "v0");
}

TEST(Rig, SelectChannelsReordersTheCoefficients) {
  const Rig& r = rig();
  const std::vector<std::string> names = {"eyeBlinkRight", "jawOpen", "browInnerUp", "mouthPressLeft"};
  const Rig sub = r.select_channels(names);
  EXPECT_EQ(sub.channel_names(), names);
  EXPECT_EQ(sub.channel_group(0), FaceGroup::eyelids);
  EXPECT_EQ(sub.channel_group(2), FaceGroup::upper_face);
  EXPECT_EQ(sub.landmark_names(), r.landmark_names());
  const Tensor ws = Tensor::from({0.3, 0.7, 0.2, 0.9}, {4});
  const Tensor wf = pose({{"eyeBlinkRight", 0.3}, {"jawOpen", 0.7}, {"browInnerUp", 0.2}, {"mouthPressLeft", 0.9}});
  EXPECT_LT(max_abs_diff(sub.distances(ws), r.distances(wf)), 1e-6);
  EXPECT_LT(max_abs_diff(sub.landmark_positions(ws), r.landmark_positions(wf)), 1e-6);
  // Only the correctives of two kept channels stay (jawOpen × mouthPressLeft is none).
  EXPECT_TRUE(sub.correctives().empty());
  const Rig jaw_and_close = r.select_channels({"mouthClose", "jawOpen"});
  ASSERT_EQ(jaw_and_close.correctives().size(), 1u);
  EXPECT_EQ(jaw_and_close.correctives()[0].channel_a, 1);
  EXPECT_EQ(jaw_and_close.correctives()[0].channel_b, 0);
  EXPECT_LT(max_abs_diff(jaw_and_close.distances(Tensor::from({0.6, 0.8}, {2})),
                         r.distances(pose({{"mouthClose", 0.6}, {"jawOpen", 0.8}}))),
            1e-6);
  EXPECT_NE(error_of([&] { r.select_channels({"tongueOut"}); }).find("tongueOut"), std::string::npos);
}

TEST(Rig, RejectsInconsistentData) {
  const Rig& r = rig();
  RigData data = r.to_data();
  auto channels = r.channel_names();
  EXPECT_NE(error_of([&] { Rig::from_data(data, {"jawOpen"}); }).find("channel names"), std::string::npos);
  RigData bad = r.to_data();
  bad.distances[0].vertex_b = 99;
  EXPECT_NE(error_of([&] { Rig::from_data(bad, channels); }).find("vertices"), std::string::npos);
  bad = r.to_data();
  bad.distances[0].axis = 'w';
  EXPECT_NE(error_of([&] { Rig::from_data(bad, channels); }).find("axis"), std::string::npos);
  bad = r.to_data();
  bad.distances[1].name = bad.distances[0].name;
  EXPECT_NE(error_of([&] { Rig::from_data(bad, channels); }).find("duplicate distance"), std::string::npos);
  bad = r.to_data();
  bad.neutral = bad.neutral.to(Dtype::f64);
  EXPECT_NE(error_of([&] { Rig::from_data(bad, channels); }).find("float32"), std::string::npos);
  channels[1] = channels[0];
  EXPECT_NE(error_of([&] { Rig::from_data(data, channels); }).find("duplicate channel"), std::string::npos);
  EXPECT_NE(error_of([&] { r.distances(Tensor::zeros({3, 5})); }).find("[rig] distances"), std::string::npos);
  EXPECT_NE(error_of([&] { r.channel_index("tongueOut"); }).find("tongueOut"), std::string::npos);
  bad = r.to_data();
  bad.correctives[0].channel_b = bad.correctives[0].channel_a;
  EXPECT_NE(error_of([&] { Rig::from_data(bad, r.channel_names()); }).find("two different channels"), std::string::npos);
  bad = r.to_data();
  bad.correctives.pop_back();
  EXPECT_NE(error_of([&] { Rig::from_data(bad, r.channel_names()); }).find("corrective deltas must be float32 [10, 22, 3]"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
