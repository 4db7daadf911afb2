#include "train/report/chapter5_claims.h"

#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <string>

namespace mograd::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double value_of(const std::vector<JsonRow>& rows, const std::string& table, const std::string& method,
                const std::string& key, const std::string& key_value, const std::string& metric) {
  for (const JsonRow& r : rows_of(rows, table, "method", method))
    if (r.text(key) == key_value) return r.number(metric).value_or(kNaN);
  return kNaN;
}

// The mouth TPR at the threshold nearest `cm` (Fig. 5.10's rows).
double mouth_tpr(const std::vector<JsonRow>& rows, const std::string& method, double cm) {
  double best = kNaN, distance = std::numeric_limits<double>::infinity();
  for (const JsonRow& r : rows_of(rows, "5.10", "method", method)) {
    if (r.text("closure") != "mouth") continue;
    const double d = std::abs(r.number("threshold").value_or(kNaN) - cm);
    if (d < distance) distance = d, best = r.number("tpr").value_or(kNaN);
  }
  return best;
}

}  // namespace

std::vector<Claim> chapter5_claims(const std::vector<JsonRow>& rows) {
  std::vector<Claim> claims;
  auto mse = [&](const char* method, const char* group) { return value_of(rows, "5.1", method, "group", group, "mse"); };
  bool lowest = true;
  std::string detail;
  for (const char* group : {"lower_face", "eyelids"}) {
    const double reg = mse("regressor", group), ours = mse("ours", group), holden = mse("holden", group);
    lowest = lowest && reg < ours && reg < holden;
    detail += fmt::format("{}{}: regressor {:.5g}, ours {:.5g}, Holden {:.5g}", detail.empty() ? "" : "; ", group, reg,
                          ours, holden);
  }
  claims.push_back({"the regressor alone has the lowest MSE (Table 5.1, lower face and eyelids)", detail, lowest});

  const double ours_tpr = mouth_tpr(rows, "ours", 0.025), holden_tpr = mouth_tpr(rows, "holden", 0.025);
  claims.push_back({"Holden et al. 2016 loses closures (lower mouth TPR than ours at 0.025 cm, Fig. 5.10)",
                    fmt::format("Holden {:.3g} vs ours {:.3g}", holden_tpr, ours_tpr), holden_tpr < ours_tpr});

  bool plausible = true;
  int scenarios = 0;
  detail.clear();
  for (const JsonRow& r : rows_of(rows, "robustness", "method", "ours")) {
    const std::string scenario = r.text("scenario");
    if (scenario == "unedited") continue;
    const double ours = r.number("implausible").value_or(kNaN);
    const double reg = value_of(rows, "robustness", "regressor", "scenario", scenario, "implausible");
    plausible = plausible && ours < reg;
    ++scenarios;
    detail += fmt::format("{}{}: {:.1f} % vs {:.1f} %", detail.empty() ? "" : "; ", scenario, 100 * ours, 100 * reg);
  }
  claims.push_back({"the autoencoder keeps edits plausible: fewer implausible frames than the regressor alone on every "
                    "unrealistic edit (ours vs regressor)",
                    detail, plausible && scenarios > 0});
  return claims;
}

}  // namespace mograd::report
