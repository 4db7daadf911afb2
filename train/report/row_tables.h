#pragma once
// Evaluation rows (json_rows.h) as report tables and claims, without knowing each table's
// columns: every field but "table" becomes a column in the order the evaluation wrote it,
// except that a thesis figure ("thesis_mse") stands just before ours ("mse"), so the two
// are read side by side.
#include <string>
#include <vector>

#include "train/report/html_report.h"
#include "train/report/json_rows.h"

namespace mograd::report {

Table table_from_rows(const std::string& caption, const std::vector<JsonRow>& rows,
                      const std::vector<std::string>& leave_out = {});

// The rows of table "claims" (method = the claim, holds, detail), each claim's text after
// `prefix` (which model it is about, when several evaluations make the same claims).
std::vector<Claim> claims_from_rows(const std::vector<JsonRow>& rows, const std::string& prefix = "");

std::string format_cell(const JsonValue& v);  // numbers to 5 significant digits; null as "-"

}  // namespace mograd::report
