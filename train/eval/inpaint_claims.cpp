#include "train/eval/inpaint_claims.h"

#include <cmath>
#include <fmt/format.h>

namespace mograd {

std::vector<ThesisClaim> inpaint_claims(const InpaintClaimScores& s, InpaintGuide guide) {
  std::vector<ThesisClaim> claims;
  // Under noisy guidance the noisy track is a baseline too: the GAN reads it, and copying it
  // into the gap has plenty of motion, most of it the tracker's.
  const bool against_noisy = guide == InpaintGuide::noisy && s.noisy;
  for (auto [what, pick] : {std::pair{"velocity", &GapScore::velocity}, std::pair{"acceleration", &GapScore::acceleration}}) {
    const double o = (s.model.*pick).log_error, l = (s.linear.*pick).log_error, c = (s.cubic.*pick).log_error;
    const double n = against_noisy ? ((*s.noisy).*pick).log_error : NAN;
    claims.push_back(
        {fmt::format("the GAN's fills are closer to real motion's {} than both interpolations{}", what,
                     against_noisy ? " and the noisy track" : ""),
         o < l && o < c && (!against_noisy || o < n),
         fmt::format("mean |log ratio| GAN {} vs linear {}, cubic {}{} (ratios {} / {} / {}{})", format_number(o, 3),
                     format_number(l, 3), format_number(c, 3),
                     against_noisy ? fmt::format(", noisy track {}", format_number(n, 3)) : "",
                     format_number((s.model.*pick).mean, 3), format_number((s.linear.*pick).mean, 3),
                     format_number((s.cubic.*pick).mean, 3),
                     against_noisy ? fmt::format(" / {}", format_number(((*s.noisy).*pick).mean, 3)) : "")});
  }
  // Life in the gaps (§6.3's "plausible motion"): the closures real motion has there. Judged
  // on the kinds the truth's gaps hold; interpolation, a held frame and the mean pose close
  // nothing, and under noisy guidance the GAN must come nearer than the track it reads.
  {
    bool within = true;
    int kinds = 0;
    std::string detail;
    for (auto [what, pick] : {std::pair{"blinks", &GapScore::blinks_per_minute}, std::pair{"lip closures", &GapScore::lip_closures_per_minute}}) {
      const double truth = s.truth.*pick, model = s.model.*pick;
      if (!(truth > 0)) continue;
      ++kinds;
      const double off = std::abs(model / truth - 1.0);
      within = within && off <= 0.3;
      if (against_noisy) within = within && off < std::abs((*s.noisy).*pick / truth - 1.0);
      detail += fmt::format("{}{}: GAN {} vs real {} a minute{}", detail.empty() ? "" : "; ", what, format_number(model, 1),
                            format_number(truth, 1),
                            against_noisy ? fmt::format(", noisy track {}", format_number((*s.noisy).*pick, 1)) : "");
    }
    if (kinds > 0)
      claims.push_back({fmt::format("the GAN's fills blink and close the lips at real motion's rates in the gaps, within 30 %{}",
                                    against_noisy ? ", nearer than the noisy track" : ""),
                        within, detail});
  }
  if (guide == InpaintGuide::visemes)
    claims.push_back({"bilabial visemes inside the gap close the mouth in >= 80 % of cases",
                      s.model.bilabials > 0 && s.model.bilabial_share() >= 0.8,
                      fmt::format("{} % of {} cases (real motion {} %, cubic {} %)",
                                  format_number(100 * s.model.bilabial_share(), 1), s.model.bilabials,
                                  format_number(100 * s.truth.bilabial_share(), 1),
                                  format_number(100 * s.cubic.bilabial_share(), 1))});
  if (guide == InpaintGuide::noisy && s.cleaner && s.noisy) {
    const double gan = s.model.mse, cleaner = s.cleaner->mse, linear = s.linear.mse, noisy = s.noisy->mse;
    claims.push_back({"noisy-guided GAN MSE within 25 % of the ch. 4 cleaner's, either way (thesis 0.013 vs 0.012), "
                      "and below linear interpolation's and the noisy track's",
                      gan <= 1.25 * cleaner && gan >= 0.75 * cleaner && gan < linear && gan < noisy,
                      fmt::format("GAN {} vs cleaner {}, linear {}, noisy track {} inside the gaps", format_number(gan),
                                  format_number(cleaner), format_number(linear), format_number(noisy))});
  }
  return claims;
}

ThesisClaim whole_take_claim(const WholeTakeScores& s) {
  return {"noisy-guided GAN on whole erased takes: MSE within 25 % of the ch. 4 cleaner's, either way (thesis 0.013 vs "
          "0.012), and below the noisy track's and the mean pose's",
          s.gan <= 1.25 * s.cleaner && s.gan >= 0.75 * s.cleaner && s.gan < s.noisy && s.gan < s.mean_pose,
          fmt::format("GAN {} vs cleaner {}, noisy track {}, mean pose {} over {} takes ({} frames)", format_number(s.gan),
                      format_number(s.cleaner), format_number(s.noisy), format_number(s.mean_pose), s.takes, s.frames)};
}

}  // namespace mograd
