#pragma once
// The claims chapter 5 makes, judged on an editing evaluation (editing_eval.h), as
// `mograd eval regressor` ends with them:
//   - the regressor alone has the lowest MSE (Table 5.1, lower face and eyelids), below the
//     mean pose's as well as the other methods';
//   - Holden et al. 2016 loses closures: a lower mouth TPR than ours at 0.025 cm (Fig. 5.10);
//   - the autoencoder keeps edits plausible: fewer implausible frames than the regressor
//     alone under every unrealistic edit of the robustness test, while still animating the
//     take (its MSE below the mean pose's in every group: the mean pose is never implausible).
// Each fails for the mean-pose editor in the role it praises (tests/train/test_editing_claims.cpp).
// The two that compare with Holden are made only when the report has a Holden model.
#include <vector>

#include "train/eval/editing_eval.h"
#include "train/eval/thesis_claim.h"

namespace mograd {

std::vector<ThesisClaim> editing_claims(const EditingReport& report);

}  // namespace mograd
