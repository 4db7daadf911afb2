// The GAN's validation (train/models/inpaint_validation.h): the selection's scores, and the
// closures it counts in the erased frames, which the plainest fills (linear interpolation,
// the mean pose) miss.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "train/face/simulator.h"
#include "train/models/inpaint_training.h"
#include "train/models/inpaint_validation.h"

namespace mograd {
namespace {

InpaintValidation figures(double error, double velocity, double marginal = NAN) {
  InpaintValidation v;
  v.error = error, v.velocity_log_error = velocity, v.marginal = marginal;
  return v;
}

// The selection scores: the error alone, or the error and the velocity error each over linear
// interpolation's, so that linear itself scores 2 and a fill better on both scores below it.
TEST(InpaintSelection, ScoresEachFigureOverLinearInterpolations) {
  const InpaintValidation linear = figures(0.02, 3.0), fill = figures(0.01, 1.5), still = figures(0.01, 6.0);
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::error, fill, linear), 0.01);
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::error_and_velocity, linear, linear), 2.0);
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::error_and_velocity, fill, linear), 1.0);
  // The same error, but fills that move too little: error alone cannot tell them apart.
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::error, still, linear),
                   selection_score(InpaintSelection::error, fill, linear));
  EXPECT_GT(selection_score(InpaintSelection::error_and_velocity, still, linear), 2.0);
  EXPECT_EQ(parse_inpaint_selection("error+velocity"), InpaintSelection::error_and_velocity);
  // L_marg in the velocity error's place: fills as still as linear's distribution score as it.
  const InpaintValidation lifeless = figures(0.01, 1.5, 0.4), lifelike = figures(0.012, 1.5, 0.1),
                          line = figures(0.02, 3.0, 0.4);
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::error_and_marginal, line, line), 2.0);
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::error_and_marginal, lifeless, line), 1.5);
  EXPECT_LT(selection_score(InpaintSelection::error_and_marginal, lifelike, line),
            selection_score(InpaintSelection::error_and_marginal, lifeless, line));
  EXPECT_EQ(parse_inpaint_selection("error+marginal"), InpaintSelection::error_and_marginal);
  EXPECT_EQ(inpaint_selection_name(InpaintSelection::error), std::string("error"));
  EXPECT_NE(test::error_of([] { parse_inpaint_selection("l1"); }).find("'l1'"), std::string::npos);
}

// lifelike: below linear's error, the fill that moves and closes most like the truth wins,
// however close to linear's error it comes; at or above linear's error nothing beats one below.
TEST(InpaintSelection, LifelikeKeepsLinearsErrorAsABarAndThenRewardsClosures) {
  auto closing = [](double error, double velocity, double blinks, double lips) {
    InpaintValidation v = figures(error, velocity);
    v.blinks = blinks, v.lip_closures = lips, v.truth_blinks = 20, v.truth_lip_closures = 30;
    return v;
  };
  const InpaintValidation line = closing(0.02, 3.0, 0, 0), still = closing(0.012, 0.3, 0, 1),
                          lively = closing(0.019, 0.3, 18, 27), too_far = closing(0.021, 0.1, 20, 30);
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::lifelike, line, line), 3.0);
  EXPECT_LT(selection_score(InpaintSelection::lifelike, lively, line),
            selection_score(InpaintSelection::lifelike, still, line));
  EXPECT_LT(selection_score(InpaintSelection::lifelike, still, line), 2.0);
  EXPECT_GT(selection_score(InpaintSelection::lifelike, too_far, line), 3.0);
  // error+velocity keeps the still fill: its lower error buys more than the closures it lacks.
  EXPECT_LT(selection_score(InpaintSelection::error_and_velocity, still, line),
            selection_score(InpaintSelection::error_and_velocity, lively, line));
  EXPECT_EQ(parse_inpaint_selection("lifelike"), InpaintSelection::lifelike);
  // A validation split without closures: the velocity error alone ranks the epochs, never NaN.
  InpaintValidation line_none = closing(0.02, 3.0, 0, 0), fill_none = closing(0.019, 0.3, 0, 0);
  line_none.truth_blinks = line_none.truth_lip_closures = fill_none.truth_blinks = fill_none.truth_lip_closures = 0;
  EXPECT_DOUBLE_EQ(selection_score(InpaintSelection::lifelike, fill_none, line_none), 0.1);
}

// A margin the windows agree on is clear: the same mean difference from linear is when every
// window shows it, and is not when a few windows carry it.
TEST(InpaintSelection, ClearlyBelowNeedsTheWindowsToAgree) {
  InpaintValidation line = figures(0.02, 3.0), steady = figures(0.019, 1.0), lucky = figures(0.019, 1.0);
  for (int i = 0; i < 10; ++i) {
    line.window_errors.push_back(1.0);
    steady.window_errors.push_back(0.95 + 0.01 * (i % 2));
    lucky.window_errors.push_back(i < 2 ? 0.25 : 1.0 + 0.01 * (i % 2));
  }
  EXPECT_TRUE(clearly_below(steady, line));
  EXPECT_FALSE(clearly_below(lucky, line));
  EXPECT_FALSE(clearly_below(line, line));
  // Without per-window errors, the errors alone decide.
  EXPECT_TRUE(clearly_below(figures(0.019, 1.0), figures(0.02, 3.0)));
  EXPECT_FALSE(clearly_below(figures(0.021, 1.0), figures(0.02, 3.0)));
}

// Closures in the fills' place of the truth's: the log error is 0 when the counts agree, and
// grows with how many a fill misses (log(n + 1) per kind for a fill that never closes).
TEST(InpaintValidation, ClosureLogErrorIsZeroForMatchedCountsAndGrowsWithMisses) {
  InpaintValidation v;
  v.blinks = v.truth_blinks = 12, v.lip_closures = v.truth_lip_closures = 20;
  EXPECT_DOUBLE_EQ(v.closure_log_error(), 0.0);
  EXPECT_DOUBLE_EQ(v.blink_ratio(), 1.0);
  v.blinks = 0, v.lip_closures = 0;
  EXPECT_NEAR(v.closure_log_error(), (std::log(13.0) + std::log(21.0)) / 2, 1e-12);
  EXPECT_DOUBLE_EQ(v.blink_ratio(), 0.0);
  v.blinks = 6;  // half the blinks: better than none
  EXPECT_LT(v.closure_log_error(), (std::log(13.0) + std::log(21.0)) / 2);
  v.truth_blinks = 0;
  EXPECT_TRUE(std::isnan(v.blink_ratio()));
}

// On the demo corpus's val split, the truth's erased frames hold blinks and lip contacts, and
// neither linear interpolation nor the mean pose makes them: both score far from a match.
TEST(InpaintValidation, TheTruthClosesInTheGapsWhereLinearAndTheMeanPoseDoNot) {
  const Dataset ds = synth::synthesize_preset("demo", 1);
  const Rig rig = Rig::from_data(*ds.rig, ds.channels);
  const std::vector<Sequence> val = inpaint_sequences(ds, "val", "speech");
  const std::vector<Window> windows = make_padded_windows(val, 200, 0.0);
  const DistanceMap loss = rig.distance_map(kRoleLoss), closures = closure_distances(rig), none;
  ASSERT_EQ(closures.num_distances(), 3);
  const InpaintValidationSet set{val, windows, 200, 2, InpaintGuide::none, loss, none, closures, false};

  const InpaintValidation linear = validate_linear_fills(set);
  EXPECT_GE(linear.truth_blinks, 3);
  EXPECT_GE(linear.truth_lip_closures, 5);
  EXPECT_LT(linear.blink_ratio(), 0.3);
  EXPECT_LT(linear.lip_closure_ratio(), 0.3);
  EXPECT_GT(linear.closure_log_error(), std::log(1.3));
  ASSERT_EQ(linear.window_errors.size(), windows.size());
  double sum = 0;
  for (double e : linear.window_errors) sum += e;
  EXPECT_NEAR(sum / linear.erased_frames, linear.error, 1e-9);

  // The mean pose of the val takes in every erased frame.
  std::vector<double> mean(static_cast<std::size_t>(ds.channels.size()), 0.0);
  double frames = 0;
  for (const Sequence& s : val)
    for (std::int64_t t = 0; t < s.clean.shape()[0]; ++t, ++frames)
      for (std::size_t c = 0; c < mean.size(); ++c) mean[c] += s.clean.data<float>()[t * mean.size() + c];
  for (double& m : mean) m /= frames;
  const InpaintValidation mean_pose = validate_fills(set, [&](const InpaintInputs& in) {
    Tensor fill = in.masked.clone();
    const std::int64_t BT = fill.shape()[0] * fill.shape()[1], C = fill.shape()[2];
    for (std::int64_t k = 0; k < BT; ++k)
      if (in.mask.data<float>()[k] != 0)
        for (std::int64_t c = 0; c < C; ++c) fill.data<float>()[k * C + c] = static_cast<float>(mean[c]);
    return Var(fill);
  });
  EXPECT_EQ(mean_pose.truth_blinks, linear.truth_blinks);  // the same masks
  EXPECT_GT(mean_pose.closure_log_error(), std::log(1.3));
}

}  // namespace
}  // namespace mograd
