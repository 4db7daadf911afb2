#include "train/eval/editing_claims.h"

#include <cmath>
#include <fmt/format.h>
#include <string>

namespace mograd {

std::vector<ThesisClaim> editing_claims(const EditingReport& r) {
  std::vector<ThesisClaim> claims;
  const auto reg = r.methods.find(EditingMethod::regressor), ours = r.methods.find(EditingMethod::ours),
             holden = r.methods.find(EditingMethod::holden);
  if (reg == r.methods.end() || ours == r.methods.end()) return claims;  // no full system evaluated
  const bool has_holden = holden != r.methods.end();

  // Below the mean pose too: a regressor that returned the mean pose would otherwise pass
  // against a worse system.
  bool lowest = true;
  std::string detail;
  for (std::size_t g = 0; g < r.layout.groups.size(); ++g) {
    const FaceGroup group = r.layout.groups[g].group;
    if (group == FaceGroup::upper_face) continue;  // Table 5.1 has no upper face
    const double m_reg = reg->second.mse(g), m_ours = ours->second.mse(g), m_mean = r.mean_pose.mse(g);
    const double m_holden = has_holden ? holden->second.mse(g) : NAN;
    lowest = lowest && m_reg < m_ours && m_reg < m_mean && (!has_holden || m_reg < m_holden);
    detail += fmt::format("{}{}: regressor {:.5g}, ours {:.5g}", detail.empty() ? "" : "; ", face_group_name(group), m_reg,
                          m_ours);
    if (has_holden) detail += fmt::format(", Holden {:.5g}", m_holden);
    detail += fmt::format(", mean pose {:.5g}", m_mean);
  }
  claims.push_back({"the regressor alone has the lowest MSE (Table 5.1, lower face and eyelids), the mean pose's included",
                    lowest, detail});

  if (has_holden) {
    const std::size_t i = nearest_threshold(r.thresholds, 0.025);
    const double tpr_ours = ours->second.mouth.at(i).tpr(), tpr_holden = holden->second.mouth.at(i).tpr();
    claims.push_back({"Holden et al. 2016 loses closures (lower mouth TPR than ours at 0.025 cm, Fig. 5.10)",
                      tpr_holden < tpr_ours, fmt::format("Holden {:.3g} vs ours {:.3g}", tpr_holden, tpr_ours)});
  }

  bool plausible = true;
  int scenarios = 0;
  detail.clear();
  for (const auto& [scenario, p] : ours->second.robustness) {
    if (scenario == "unedited") continue;
    const auto alone = reg->second.robustness.find(scenario);
    const double share_reg = alone == reg->second.robustness.end() ? NAN : alone->second.share();
    plausible = plausible && p.share() < share_reg;
    ++scenarios;
    detail += fmt::format("{}{}: {:.1f} % vs {:.1f} %", detail.empty() ? "" : "; ", scenario, 100 * p.share(),
                          100 * share_reg);
  }
  // Still animating the take: the mean pose is never implausible.
  bool animates = true;
  for (std::size_t g = 0; g < r.layout.groups.size(); ++g) animates = animates && ours->second.mse(g) < r.mean_pose.mse(g);
  detail += fmt::format("; ours' MSE below the mean pose's in every group: {}", animates ? "yes" : "no");
  claims.push_back({"the autoencoder keeps edits plausible: fewer implausible frames than the regressor alone on every "
                    "unrealistic edit (ours vs regressor), its MSE below the mean pose's",
                    plausible && scenarios > 0 && animates, detail});
  return claims;
}

}  // namespace mograd
