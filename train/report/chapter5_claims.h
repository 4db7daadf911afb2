#pragma once
// Chapter 5's claims, marked on `mograd eval regressor --json`'s rows. That evaluation
// prints Table 5.1, Fig. 5.10 and the robustness test but, unlike the cleaner's and the
// GAN's, no claims, so the report judges the three the thesis makes (README, chapter 5).
#include <vector>

#include "train/report/html_report.h"
#include "train/report/json_rows.h"

namespace mograd::report {

std::vector<Claim> chapter5_claims(const std::vector<JsonRow>& regressor_eval_rows);

}  // namespace mograd::report
