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

}  // namespace mograd
