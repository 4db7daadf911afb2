#pragma once
// A claim of the thesis judged on an evaluation's own numbers: what the thesis says, whether
// it holds on this data, and the numbers behind the verdict. Every `mograd eval` ends with
// its claims (train/cli/claims_output.h prints them), and the report reads them back.
#include <string>

namespace mograd {

struct ThesisClaim {
  std::string what;
  bool holds = false;
  std::string detail;
};

// `v` with `digits` decimals, "-" when not finite (a figure the thesis or the data lacks):
// how a claim's detail and a table quote a number.
std::string format_number(double v, int digits = 5);

}  // namespace mograd
