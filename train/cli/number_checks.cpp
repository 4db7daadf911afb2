#include "train/cli/number_checks.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <functional>

namespace mograd {
namespace {

// The option's text as a finite number, or nothing (NaN, infinities, trailing text).
bool parse_finite(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return *end == '\0' && errno != ERANGE && std::isfinite(value);
}

std::string bound(double v) { return fmt::format("{:g}", v); }

CLI::Validator check(std::string expected, std::function<bool(double)> ok) {
  return CLI::Validator(
      [expected, ok](std::string& text) -> std::string {
        double v = 0;
        if (parse_finite(text, v) && ok(v)) return {};
        return fmt::format("expected {}, got '{}'", expected, text);
      },
      expected);
}

}  // namespace

CLI::Validator positive_number() {
  return check("a number > 0", [](double v) { return v > 0; });
}

CLI::Validator non_negative_number() {
  return check("a number >= 0", [](double v) { return v >= 0; });
}

CLI::Validator number_in(double lo, double hi) {
  return check(fmt::format("a number in [{}, {}]", bound(lo), bound(hi)), [lo, hi](double v) { return v >= lo && v <= hi; });
}

CLI::Validator integer_in(long long lo, long long hi) {
  return check(fmt::format("an integer in [{}, {}]", lo, hi),
               [lo, hi](double v) { return std::floor(v) == v && v >= static_cast<double>(lo) && v <= static_cast<double>(hi); });
}

CLI::Validator positive_integer() {
  return check("an integer >= 1", [](double v) { return std::floor(v) == v && v >= 1 && v <= 1e18; });
}

CLI::Validator non_negative_integer() {
  return check("an integer >= 0", [](double v) { return std::floor(v) == v && v >= 0 && v <= 1e18; });
}

}  // namespace mograd
