#include "train/loop/nonfinite_guard.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <limits>

#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

// NaN without its sign: "-nan" reads like a different value.
std::string shown(double v) { return std::isnan(v) ? std::string("nan") : fmt::format("{:.5g}", v); }

}  // namespace

std::string nonfinite_in_step(const LossTerms& terms, const NamedParameters& params) {
  bool bad_term = false;
  std::string listed;
  for (const auto& [name, value] : terms) {
    bad_term = bad_term || !std::isfinite(value);
    listed += fmt::format("{}{} {}", listed.empty() ? "" : ", ", name, shown(value));
  }
  std::string first_bad;
  int bad_params = 0, with_grads = 0;
  for (const auto& [name, p] : params) {
    if (!p.grad().defined()) continue;
    ++with_grads;
    const Tensor& g = p.grad().value();
    if (all_finite(g)) continue;
    if (++bad_params > 1) continue;
    const auto [index, value] = first_non_finite(g);
    first_bad = fmt::format("the gradient of '{}' holds {} at element {} of {}", name, shown(value), index, g.numel());
  }
  if (!bad_term && bad_params == 0) return "";
  std::string out = fmt::format("the loss terms are {}", listed);
  if (bad_params == 0) return out + fmt::format("; every gradient is finite ({} parameters)", with_grads);
  return out + fmt::format("; {} ({} of {} parameters' gradients are not finite)", first_bad, bad_params, with_grads);
}

void poison_gradient_for_test(std::int64_t epoch, std::int64_t batch, const std::string& step,
                              const NamedParameters& params) {
  struct At {
    long long epoch = 0, batch = 0;
    std::string step;
  };
  static const At at = [] {
    At a;
    char name[64] = "";
    const char* v = std::getenv("MOGRAD_POISON_GRAD");
    if (v && std::sscanf(v, "%lld:%lld:%63[^\n]", &a.epoch, &a.batch, name) < 2) a.epoch = a.batch = 0;
    a.step = name;
    return a;
  }();
  if (at.epoch != epoch || at.batch != batch || (!at.step.empty() && at.step != step)) return;
  for (const auto& [name, p] : params) {
    if (!p.grad().defined()) continue;
    Tensor g = p.grad().value();
    if (g.dtype() == Dtype::f32) g.data<float>()[0] = std::numeric_limits<float>::quiet_NaN();
    else g.data<double>()[0] = std::numeric_limits<double>::quiet_NaN();
    return;
  }
}

}  // namespace mograd
