// The chapter 6 claims (train/eval/inpaint_claims.h) can fail: on the gaps of a simulated
// speech set, a trivial fill in the GAN's place — linear interpolation, the last kept frame
// held, the mean pose of the kept frames, and under noisy guidance the noisy track it reads
// — fails every claim of every guidance, while the
// truth itself, scored as a fill, passes the ones it can (a fill cannot beat its own copy):
// motion, closure rates and bilabials.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tests/support/synthetic_corpus.h"
#include "train/eval/inpaint_claims.h"
#include "train/eval/mean_pose.h"
#include "train/models/inpaint_training.h"

namespace mograd {
namespace {

constexpr std::int64_t kFrames = 200, kGap = 75;

struct Corpus {
  Dataset ds;
  std::vector<GapCase> cases;
  std::vector<Tensor> truth, linear, cubic, noisy;
  Rig rig = standard_rig();
};

const Corpus& corpus() {
  static const Corpus c = [] {
    Corpus c;
    c.ds = test::simulated_corpus(3, 3, [](int s, int k, synth::SequenceSpec& spec) {
      spec.id = fmt::format("s{}t{}", s, k);
      spec.subject = fmt::format("s{}", s);
      spec.split = "test";
      spec.group = "speech";
      spec.sentences = 4;
    });
    c.cases = place_gaps(c.ds.sequences, kFrames, kGap, 7);
    for (const GapCase& g : c.cases) {
      c.truth.push_back(window_truth(c.ds.sequences, g, kFrames));
      c.linear.push_back(linear_gap_fill(c.truth.back(), g.gap));
      c.cubic.push_back(cubic_gap_fill(c.truth.back(), g.gap));
      // The tracker's own frames in the gap: the raw noisy track as a fill.
      const Sequence& s = c.ds.sequences[g.window.sequence];
      Tensor fill = c.truth.back().clone();
      const std::int64_t C = fill.shape()[1];
      std::copy(s.noisy.data<float>() + (g.window.start + g.gap.begin) * C,
                s.noisy.data<float>() + (g.window.start + g.gap.end) * C, fill.data<float>() + g.gap.begin * C);
      c.noisy.push_back(std::move(fill));
    }
    return c;
  }();
  return c;
}

GapScore score(const std::vector<Tensor>& fills) {
  const Corpus& c = corpus();
  return score_gap_fills(c.ds.sequences, c.cases, fills, kFrames, &c.rig, kInpaintFps);
}

// Every gap filled by `fill(truth, gap)`.
template <class F> std::vector<Tensor> fills_by(F fill) {
  std::vector<Tensor> out;
  for (std::size_t i = 0; i < corpus().cases.size(); ++i) out.push_back(fill(corpus().truth[i], corpus().cases[i].gap));
  return out;
}

Tensor held_last_kept_frame(const Tensor& truth, FrameGap gap) {
  Tensor f = truth.clone();
  const std::int64_t C = f.shape()[1];
  float* p = f.data<float>();
  for (std::int64_t t = gap.begin; t < gap.end; ++t) std::copy(p + (gap.begin - 1) * C, p + gap.begin * C, p + t * C);
  return f;
}

Tensor mean_pose_of_kept_frames(const Tensor& truth, FrameGap gap) {
  Tensor f = truth.clone();
  const std::int64_t T = f.shape()[0], C = f.shape()[1];
  float* p = f.data<float>();
  std::vector<double> mean(static_cast<std::size_t>(C), 0.0);
  for (std::int64_t t = 0; t < T; ++t)
    if (t < gap.begin || t >= gap.end)
      for (std::int64_t c = 0; c < C; ++c) mean[c] += p[t * C + c] / static_cast<double>(T - gap.frames());
  for (std::int64_t t = gap.begin; t < gap.end; ++t)
    for (std::int64_t c = 0; c < C; ++c) p[t * C + c] = static_cast<float>(mean[c]);
  return f;
}

InpaintClaimScores scores_with(const GapScore& model) {
  const Corpus& c = corpus();
  // The cleaner's place taken by the noisy track itself: a trivial fill must fail even
  // against a cleaner as poor as doing nothing.
  return {score(c.truth), score(c.linear), score(c.cubic), model, score(c.noisy), score(c.noisy)};
}

TEST(InpaintClaims, EveryClaimFailsForATrivialFill) {
  ASSERT_GE(corpus().cases.size(), 6u);
  struct Trivial {
    const char* name;
    GapScore score;
    bool reads_the_noisy_track;  // a baseline only where the GAN is given that track
  };
  const std::vector<Trivial> trivial{{"linear interpolation", score(corpus().linear), false},
                                     {"the last kept frame held", score(fills_by(held_last_kept_frame)), false},
                                     {"the mean pose", score(fills_by(mean_pose_of_kept_frames)), false},
                                     {"the noisy track", score(corpus().noisy), true}};
  for (const auto& [name, s, noisy_only] : trivial)
    for (InpaintGuide guide : {InpaintGuide::visemes, InpaintGuide::noisy, InpaintGuide::controls}) {
      if (noisy_only && guide != InpaintGuide::noisy) continue;
      const std::vector<ThesisClaim> claims = inpaint_claims(scores_with(s), guide);
      EXPECT_EQ(claims.size(), guide == InpaintGuide::controls ? 3u : 4u);
      for (const ThesisClaim& claim : claims)
        EXPECT_FALSE(claim.holds) << name << " (" << inpaint_guide_name(guide) << " guidance) passes '" << claim.what
                                  << "': " << claim.detail;
    }
}

TEST(InpaintClaims, TheTruthAsAFillPassesTheMotionClosureAndBilabialClaims) {
  const std::vector<ThesisClaim> claims = inpaint_claims(scores_with(score(corpus().truth)), InpaintGuide::visemes);
  ASSERT_EQ(claims.size(), 4u);
  for (const ThesisClaim& claim : claims) EXPECT_TRUE(claim.holds) << claim.what << ": " << claim.detail;
}

// §6.3.3.2's whole-take claim, on the corpus's whole takes: the noisy track copied (what the
// GAN reads) and the takes' mean pose in the GAN's place fail it, against a cleaner as good as
// either; a GAN as close to the cleaner as the thesis's, and better than both, passes.
TEST(InpaintClaims, TheWholeTakeClaimFailsForTheNoisyTrackAndTheMeanPose) {
  const std::vector<Sequence>& takes = corpus().ds.sequences;
  double noisy = 0, mean = 0, values = 0;
  const std::int64_t C = takes.front().clean.shape()[1];
  const Tensor pose = mean_pose(takes);
  std::int64_t frames = 0;
  for (const Sequence& s : takes) {
    frames += s.frames();
    for (std::int64_t i = 0; i < s.frames() * C; ++i) {
      const double x = s.clean.data<float>()[i];
      noisy += std::pow(s.noisy.data<float>()[i] - x, 2);
      mean += std::pow(pose.data<float>()[i % C] - x, 2);
      values += 1;
    }
  }
  WholeTakeScores w{.gan = noisy / values, .cleaner = noisy / values, .noisy = noisy / values, .mean_pose = mean / values,
                    .takes = static_cast<std::int64_t>(takes.size()), .frames = frames};
  EXPECT_FALSE(whole_take_claim(w).holds) << "the noisy track: " << whole_take_claim(w).detail;
  w.gan = w.cleaner = w.mean_pose;
  EXPECT_FALSE(whole_take_claim(w).holds) << "the mean pose: " << whole_take_claim(w).detail;
  w.cleaner = 0.8 * std::min(w.noisy, w.mean_pose);
  w.gan = 1.08 * w.cleaner;  // 0.013 against 0.012
  EXPECT_TRUE(whole_take_claim(w).holds) << whole_take_claim(w).detail;
  w.gan = 0.5 * w.cleaner;  // far better than the cleaner: not the thesis's result either
  EXPECT_FALSE(whole_take_claim(w).holds) << whole_take_claim(w).detail;
}

}  // namespace
}  // namespace mograd
