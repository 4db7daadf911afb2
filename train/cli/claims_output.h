#pragma once
// The claims an evaluation ends with, one ResultTable: as text under `heading`, one
// "[holds] what: detail" line each, or with --json one row each, {"table": "claims", "method":
// what, "holds", "detail"}, which the report (train/report/row_tables.h, claims_from_rows) reads back.
#include <string>
#include <vector>

#include "train/eval/thesis_claim.h"

namespace mograd {

void print_claims(const std::vector<ThesisClaim>& claims, bool json, const std::string& heading);

}  // namespace mograd
