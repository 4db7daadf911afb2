// Chapter 5's claims (train/eval/editing_claims.h) judged on reports of trivial editors: the
// mean pose (every frame the takes' mean), a constant pose outside the rig's range, and the
// oracle that returns the take itself. Each claim fails when the method it praises is the
// mean pose, and all three hold for a report built to satisfy them, so none is vacuous.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <map>

#include "tensor/random.h"
#include "train/eval/editing_claims.h"
#include "train/eval/editing_eval.h"
#include "train/eval/mean_pose.h"
#include "train/face/simulator.h"

namespace mograd {
namespace {

using Editor = std::function<Tensor(const Sequence&)>;

std::vector<Sequence> speech_takes() {
  std::vector<Sequence> takes;
  Generator gen(5);
  for (int k = 0; k < 2; ++k) {
    synth::SequenceSpec spec;
    spec.id = "take" + std::to_string(k);
    spec.subject = "s0";
    spec.split = "test";
    spec.group = "speech";
    spec.sentences = 3;
    spec.frames = 300;
    spec.fps = 25;
    takes.push_back(synth::simulate_sequence(standard_rig(), synth::sample_subject_style(gen), spec, gen.next_u64()));
  }
  return takes;
}

class EditingClaims : public ::testing::Test {
 protected:
  void SetUp() override {
    takes_ = speech_takes();
    layout_ = make_editing_layout(standard_rig(), takes_);
    mean_ = mean_pose(takes_);
  }

  Editor mean_pose_editor() const {
    return [this](const Sequence& s) { return held_pose(mean_, s.frames()); };
  }
  Editor pose_of(float value) const {
    return [this, value](const Sequence& s) { return held_pose(Tensor::full({mean_.size(0)}, value), s.frames()); };
  }
  static Editor oracle(float noise = 0.0f) {
    return [noise](const Sequence& s) {
      Tensor out = s.clean.clone();
      Generator gen(3);
      for (std::int64_t i = 0; i < out.numel(); ++i)
        out.data<float>()[i] = std::clamp(out.data<float>()[i] + noise * static_cast<float>(gen.normal()), 0.0f, 1.0f);
      return out;
    };
  }

  // A report as evaluate_editing builds one, each method's output from its editor; the
  // robustness scenarios see the same output (these editors ignore the controls).
  EditingReport report(const std::map<EditingMethod, Editor>& editors) const {
    EditingReport r;
    r.layout = layout_;
    r.thresholds = closure_thresholds();
    for (const Sequence& s : takes_) {
      add_method_score(r.mean_pose, score_editing_take(layout_, s.clean, held_pose(mean_, s.frames()), r.thresholds));
      for (const auto& [m, editor] : editors) {
        const Tensor out = editor(s);
        EditingScore score = score_editing_take(layout_, s.clean, out, r.thresholds);
        for (const Scenario& sc : robustness_scenarios()) score.robustness[sc.name] = check_plausibility(layout_, out);
        add_method_score(r.methods[m], score);
      }
      r.frames += s.frames();
      ++r.takes;
    }
    return r;
  }

  static std::vector<bool> verdicts(const EditingReport& r) {
    std::vector<bool> out;
    for (const ThesisClaim& c : editing_claims(r)) out.push_back(c.holds);
    return out;
  }

  std::vector<Sequence> takes_;
  EditingLayout layout_;
  Tensor mean_;
};

TEST_F(EditingClaims, TheTakesHaveTheClosuresTheClaimsCount) {
  const EditingReport r = report({{EditingMethod::ours, oracle()}});
  const std::size_t i = nearest_threshold(r.thresholds, 0.025);
  EXPECT_GT(r.methods.at(EditingMethod::ours).mouth.at(i).tpr(), 0.9);
  EXPECT_EQ(r.mean_pose.mouth.at(i).tpr(), 0.0);  // the mean pose's lips never meet
}

TEST_F(EditingClaims, NoneHoldsWhenEveryMethodIsTheMeanPose) {
  const auto v = verdicts(report(
      {{EditingMethod::regressor, mean_pose_editor()}, {EditingMethod::ours, mean_pose_editor()}, {EditingMethod::holden, mean_pose_editor()}}));
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v, std::vector<bool>({false, false, false}));
}

// Against systems worse than it, the mean pose as "the regressor alone" would have the lowest
// MSE of the three methods: the claim asks for lower than the mean pose's too.
TEST_F(EditingClaims, TheMeanPoseIsNotTheBestRegressorAgainstWorseSystems) {
  const auto claims = editing_claims(report(
      {{EditingMethod::regressor, mean_pose_editor()}, {EditingMethod::ours, pose_of(0.0f)}, {EditingMethod::holden, pose_of(0.0f)}}));
  EXPECT_FALSE(claims.at(0).holds) << claims.at(0).detail;
}

// The mean pose is never implausible: as "ours" against an out-of-range regressor it would
// keep every edit plausible; the claim asks that ours still animate the take.
TEST_F(EditingClaims, TheMeanPoseKeepsNoEditPlausibleAndLosesNoClosureToHolden) {
  const auto claims = editing_claims(report(
      {{EditingMethod::regressor, pose_of(1.5f)}, {EditingMethod::ours, mean_pose_editor()}, {EditingMethod::holden, pose_of(0.0f)}}));
  ASSERT_EQ(claims.size(), 3u);
  EXPECT_FALSE(claims.at(1).holds) << claims.at(1).detail;  // ours keeps no closure for Holden to lose
  EXPECT_FALSE(claims.at(2).holds) << claims.at(2).detail;
}

TEST_F(EditingClaims, AllHoldForAReportThatMeetsThem) {
  const auto claims = editing_claims(report(
      {{EditingMethod::regressor, oracle()}, {EditingMethod::ours, oracle(0.01f)}, {EditingMethod::holden, mean_pose_editor()}}));
  ASSERT_EQ(claims.size(), 3u);
  EXPECT_TRUE(claims.at(0).holds) << claims.at(0).detail;
  EXPECT_TRUE(claims.at(1).holds) << claims.at(1).detail;
  // The oracle regressor is as plausible as ours: "fewer implausible frames" cannot hold.
  EXPECT_FALSE(claims.at(2).holds) << claims.at(2).detail;
  const auto plausible = editing_claims(report(
      {{EditingMethod::regressor, pose_of(1.5f)}, {EditingMethod::ours, oracle(0.01f)}, {EditingMethod::holden, mean_pose_editor()}}));
  EXPECT_TRUE(plausible.at(2).holds) << plausible.at(2).detail;
}

}  // namespace
}  // namespace mograd
