#include "train/eval/thesis_claim.h"

#include <cmath>
#include <fmt/format.h>

namespace mograd {

std::string format_number(double v, int digits) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "-"; }

}  // namespace mograd
