// The ch. 5 model's pieces that need no training: its layout of the standard rig, the model
// file, whole-take animation of any length, salt and pepper, and the plausibility test.
#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "tensor/ops_elementwise.h"
#include "train/eval/plausibility.h"
#include "tensor/ops_linalg.h"
#include "train/models/distance_map_state.h"
#include "train/models/editing_system.h"
#include "train/models/regressor_windows.h"

namespace mograd {
namespace {

EditingLayout rest_layout() {
  Sequence s;
  s.id = "rest";
  s.clean = Tensor::zeros({4, 34});
  s.clean.data<float>()[0] = 0.5f;  // jawOpen moves in frame 0: channel range [0, 0.5]
  return make_editing_layout(standard_rig(), {s});
}

TEST(EditingLayout, TheStandardRigsThreeGroups) {
  const EditingLayout l = rest_layout();
  ASSERT_EQ(l.groups.size(), 3u);
  const GroupLayout& lower = l.group(FaceGroup::lower_face);
  EXPECT_EQ(lower.channels.size(), 23u);
  EXPECT_EQ(lower.controls.size(), 6u);
  EXPECT_EQ(l.group(FaceGroup::eyelids).controls.size(), 2u);
  EXPECT_EQ(l.group(FaceGroup::upper_face).controls.size(), 4u);
  EXPECT_TRUE(l.group(FaceGroup::upper_face).closeness.empty());
  EXPECT_EQ(l.group(FaceGroup::eyelids).closeness.size(), 2u);  // the two eyelid gaps
  EXPECT_FLOAT_EQ(l.channel_max[0], 0.5f);
}

TEST(EditingLayout, ConfigRoundTripAndItsErrors) {
  const EditingLayout l = rest_layout();
  const auto config = l.to_config();
  const StateDict buffers = distance_map_buffers(l.rig_distances);
  const EditingLayout back = EditingLayout::from_config(config, buffers, "m.h5");
  EXPECT_EQ(back.channels, l.channels);
  const Tensor w = test::random_tensor({9, 34}, 5, 0.0, 1.0, Dtype::f32);
  EXPECT_EQ(max_abs_diff(back.measure(w), l.measure(w)), 0.0);  // correctives and Euclidean distances kept
  EXPECT_EQ(back.group(FaceGroup::lower_face).controls, l.group(FaceGroup::lower_face).controls);
  EXPECT_EQ(back.distance_mean, l.distance_mean);
  auto broken = config;
  broken["layout.eyelids.channels"] = "23,99";
  EXPECT_NE(test::error_of([&] { EditingLayout::from_config(broken, buffers, "m.h5"); })
                .find("m.h5: config 'layout.eyelids.channels' is '99', expected an integer in [0, 33]"),
            std::string::npos);
  broken = config;
  broken.erase("layout.channel_max");
  EXPECT_NE(test::error_of([&] { EditingLayout::from_config(broken, buffers, "m.h5"); }).find("m.h5: config has no 'layout.channel_max'"),
            std::string::npos);
  broken = config;
  broken["layout.distance_correctives"] = "0:x";
  EXPECT_NE(test::error_of([&] { EditingLayout::from_config(broken, buffers, "m.h5"); })
                .find("m.h5: config 'layout.distance_correctives' is 'x', expected an integer ≥ 0"),
            std::string::npos);
}

// A model written before the rig was nonlinear holds the distances as d0 and a, and no
// distance entries in its config: it loads, and measures controls as the linear rig it was.
TEST(EditingSystem, AnOldModelLoadsAsALinearRig) {
  Generator gen(3);
  EditingConfig config;
  config.widths = {8, 16};
  EditingSystem system(rest_layout(), config, gen);
  Checkpoint old = system.checkpoint();
  const DistanceCoefficients linear = system.layout().rig_distances.linearisation_at(Tensor::zeros({34}));
  for (const char* name : {"distance_offset", "distance_basis", "distance_corrective_basis"}) old.weights.erase(name);
  old.config.erase("layout.distance_euclidean");
  old.config.erase("layout.distance_correctives");
  old.weights["distance_d0"] = linear.d0;
  old.weights["distance_a"] = linear.a;
  const auto back = EditingSystem::from_checkpoint(old, "old.h5");
  EXPECT_TRUE(back->layout().rig_distances.is_linear());
  const Tensor w = test::random_tensor({6, 34}, 8, 0.0, 1.0, Dtype::f32);
  EXPECT_LT(max_abs_diff(back->layout().measure(w), add(matmul(w, linear.a), linear.d0)), 1e-5);
  const Tensor controls = system.layout().measure(w);
  const EditingMethod method = system.methods().back();
  EXPECT_EQ(max_abs_diff(back->animate(controls, method), system.animate(controls, method)), 0.0);  // the same networks
  // Saved again, it is written in today's form.
  EXPECT_TRUE(back->checkpoint().weights.contains("distance_offset"));
}

class EditingFile : public test::TempDirTest {};

TEST_F(EditingFile, AnyTakeLengthAnimatesAndTheFileGivesItBack) {
  Generator gen(3);
  for (EditingArchitecture arch : {EditingArchitecture::ours, EditingArchitecture::holden}) {
    EditingConfig config;
    config.system = arch;
    config.widths = {8, 16};
    EditingSystem system(rest_layout(), config, gen);
    const Tensor controls = system.layout().measure(test::random_tensor({37, 34}, 4, 0.0, 1.0, Dtype::f32));
    const EditingMethod method = system.methods().back();
    const Tensor y = system.animate(controls, method);  // 37 frames: padded to the pooling factor, then cropped
    EXPECT_EQ(y.shape(), (Shape{37, 34}));
    save_checkpoint(path("m.h5"), system.checkpoint());
    const auto back = EditingSystem::load(path("m.h5"));
    EXPECT_EQ(max_abs_diff(back->animate(controls, method), y), 0.0);
  }
  EditingConfig baseline;
  baseline.system = EditingArchitecture::holden;
  EditingSystem holden(rest_layout(), baseline, gen);
  EXPECT_NE(test::error_of([&] { holden.animate(Tensor::zeros({4, 18}), EditingMethod::ours); }).find("has only the 'holden' output"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] { holden.animate(Tensor::zeros({4, 3}), EditingMethod::holden); }).find("expected float32 control distances [T, 18]"),
            std::string::npos);
}

// A checkpoint's config is only the file's word: U-Nets of 10^6 channels declared beside the
// rig's two distance tensors (a few kB) are refused before they are built, naming the file
// and the sizes, instead of asking the system for terabytes.
TEST(EditingSystem, RefusesAConfigLargerThanItsWeights) {
  Generator gen(3);
  EditingConfig config;
  config.widths = {8, 16};
  Checkpoint c = EditingSystem(rest_layout(), config, gen).checkpoint();
  c.config["unet.widths"] = "1000000,1000000";
  for (auto it = c.weights.begin(); it != c.weights.end();)
    it = it->first.starts_with("distance_") ? std::next(it) : c.weights.erase(it);
  const std::string error = test::error_of([&] { (void)EditingSystem::from_checkpoint(c, "big.h5"); });
  EXPECT_NE(error.find("big.h5: config declares U-Nets of widths 1000000,1000000, 2 blocks a level: building it needs "
                       "more than 64.0 MiB of tensors"),
            std::string::npos)
      << error;
}

TEST(SaltAndPepper, ReplacesAboutTheShareAskedWithTheExtremes) {
  const EditingLayout l = rest_layout();
  const GroupLayout& g = l.group(FaceGroup::lower_face);
  Generator gen(9);
  const Tensor clean = Tensor::full({100, 64, 6}, 0.123);
  const Tensor noisy = salt_and_pepper(clean, l, g, 0.2, gen);
  std::int64_t changed = 0, extreme = 0;
  const float* v = noisy.data<float>();
  for (std::int64_t i = 0; i < noisy.numel(); ++i) {
    const std::int64_t d = g.controls[i % 6];
    if (v[i] == 0.123f) continue;
    ++changed;
    extreme += v[i] == l.distance_max[d] - l.distance_mean[d] || v[i] == l.distance_min[d] - l.distance_mean[d];
  }
  EXPECT_NEAR(static_cast<double>(changed) / static_cast<double>(noisy.numel()), 0.2, 0.01);
  EXPECT_EQ(extreme, changed);
}

TEST(Plausibility, TheRestPoseIsPlausibleAnOverdrivenJawIsNot) {
  const EditingLayout l = rest_layout();
  Tensor w = Tensor::zeros({3, 34});
  EXPECT_EQ(check_plausibility(l, w).implausible, 0);
  w.data<float>()[34 + 0] = 0.9f;  // jawOpen 0.9 in frame 1, the data's range ending at 0.5
  const Plausibility p = check_plausibility(l, w);
  EXPECT_EQ(p.implausible, 1);
  EXPECT_EQ(p.out_of_range, 1);
  EXPECT_DOUBLE_EQ(p.share(), 1.0 / 3.0);
}

TEST(Plausibility, CrossedEyelidsAreCaught) {
  const EditingLayout l = rest_layout();
  const std::int64_t gap = l.distance_index("eyelid_gap_right"), blink = 24;  // eyeBlinkRight
  ASSERT_EQ(l.channels[blink], "eyeBlinkRight");
  // The blink weight that puts the right lids half a millimetre past each other.
  // The gap is affine in the blink alone (its only corrective is with eyeSquint, at 0 here).
  const DistanceCoefficients at_rest = l.rig_distances.linearisation_at(Tensor::zeros({34}));
  const float per_unit = at_rest.a.at({blink, gap}), rest = at_rest.d0.at({gap});
  Tensor w = Tensor::zeros({1, 34});
  w.data<float>()[blink] = (-0.06f - rest) / per_unit;
  EditingLayout wide = l;
  wide.channel_max[blink] = 10.0f;  // so that only the crossing counts
  const Plausibility p = check_plausibility(wide, w);
  EXPECT_EQ(p.lids_crossed, 1);
  EXPECT_EQ(p.implausible, 1);
}

}  // namespace
}  // namespace mograd
