#pragma once
// The thesis's chapter 6 claims, judged on the gap scores of one `mograd eval inpaint` run
// (train/eval/inpaint_eval.h). Each is stated so that a trivial fill fails it — linear
// interpolation, a copy of the last kept frame, the mean pose, and under noisy guidance the
// noisy track it reads (tests/train/test_inpaint_claims.cpp):
//   velocity, acceleration  the model's mean |log ratio| to real motion below both
//                           interpolations' (strictly: linear itself ties and fails), and
//                           under noisy guidance below the noisy track's too;
//   closure rates           blinks and lip closures a minute within 30 % of real motion's in
//                           the same gaps (the kinds the truth's gaps hold), and under noisy
//                           guidance nearer to them than the noisy track's;
//   bilabials (visemes)     the mouth closes in at least 80 % of the gaps' M/B/P runs;
//   noisy guidance          the gap MSE within 25 % of the chapter 4 cleaner's, either way (the
//                           thesis: 0.013 against 0.012), and below both linear
//                           interpolation's and the raw noisy track's: close to a cleaner that
//                           is no better than doing nothing would mean nothing.
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "train/eval/inpaint_eval.h"
#include "train/eval/thesis_claim.h"

namespace mograd {

struct InpaintClaimScores {
  GapScore truth, linear, cubic, model;
  std::optional<GapScore> cleaner, noisy;  // the cleaner's and the raw track's fills of the same gaps
};

std::vector<ThesisClaim> inpaint_claims(const InpaintClaimScores& s, InpaintGuide guide);

// §6.3.3.2: whole test takes erased and regenerated from the noisy track, MSE over every
// frame (NaN: not measured).
struct WholeTakeScores {
  double gan = NAN, cleaner = NAN, noisy = NAN, mean_pose = NAN;  // mean pose: of the takes themselves
  std::int64_t takes = 0, frames = 0;
};

// The noisy-guided GAN's whole-take MSE within 25 % of the cleaner's either way (the thesis:
// 0.013 against 0.012) and below the noisy track's and the mean pose's: a copy of the noisy
// track, or the mean pose, fails it.
ThesisClaim whole_take_claim(const WholeTakeScores& s);

}  // namespace mograd
