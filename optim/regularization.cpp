#include "optim/regularization.h"

#include <algorithm>
#include <cmath>

#include "autograd/ops.h"
#include "optim/fused.h"
#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

// Σ x_i² in float64: fixed chunks (independent of the thread count) summed in order.
double sum_of_squares(const Tensor& x) {
  constexpr std::int64_t kChunk = 4096;
  const std::int64_t n = x.numel();
  const std::int64_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<double> partial(static_cast<std::size_t>(chunks), 0.0);
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* p = x.data<T>();
    parallel_for(chunks, std::max<std::int64_t>(1, kParallelGrain / kChunk), [&](std::int64_t c0, std::int64_t c1) {
      for (std::int64_t c = c0; c < c1; ++c) {
        const std::int64_t s = c * kChunk, len = std::min(kChunk, n - s);
        partial[static_cast<std::size_t>(c)] = ConstSegment<T>(p + s, len).template cast<double>().square().sum();
      }
    });
  });
  double total = 0.0;
  for (double v : partial) total += v;
  return total;
}

}  // namespace

Var l2_penalty(const std::vector<Var>& parameters) {
  Var total;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const Var& p = parameters[i];
    if (!p.defined()) fail("[l2_penalty] parameter {} is undefined", i);
    if (total.defined() && p.dtype() != total.dtype())
      fail("[l2_penalty] parameter {} is {}, the ones before it {}", i, dtype_name(p.dtype()), dtype_name(total.dtype()));
    Var term = sum(square(p));
    total = total.defined() ? total + term : term;
  }
  return total.defined() ? total : Var(Tensor::scalar(0.0));
}

Var l2_penalty(const NamedParameters& parameters, const ParameterFilter& keep) {
  std::vector<Var> ps;
  for (const auto& [name, p] : parameters)
    if (!keep || keep(name, p)) ps.push_back(p);
  return l2_penalty(ps);
}

bool weights_only(const std::string&, const Var& parameter) { return parameter.rank() >= 2; }

NamedParameters filter_parameters(const NamedParameters& parameters, const ParameterFilter& keep) {
  NamedParameters out;
  for (const auto& np : parameters)
    if (keep(np.first, np.second)) out.push_back(np);
  return out;
}

namespace {

// The parameters with a defined gradient, each once, in order.
std::vector<Var> with_grads(const std::vector<Var>& parameters) {
  std::vector<Var> out;
  for (const Var& p : parameters) {
    if (!p.defined() || !p.grad().defined()) continue;
    if (std::any_of(out.begin(), out.end(), [&](const Var& q) { return q.same(p); })) continue;
    out.push_back(p);
  }
  return out;
}

double total_norm(const std::vector<Var>& ps) {
  double total = 0.0;
  for (const Var& p : ps) total += sum_of_squares(p.grad().value());
  return std::sqrt(total);
}

}  // namespace

double grad_norm(const std::vector<Var>& parameters) { return total_norm(with_grads(parameters)); }

double clip_grad_norm(const std::vector<Var>& parameters, double max_norm, bool error_if_nonfinite) {
  if (!(max_norm >= 0)) fail("[clip_grad_norm] invalid max_norm {}: expected max_norm >= 0", max_norm);
  NoGradGuard no_grad;
  const std::vector<Var> ps = with_grads(parameters);
  const double total = total_norm(ps);
  if (error_if_nonfinite && !std::isfinite(total))
    fail("[clip_grad_norm] the total gradient norm is {}: some gradient is not finite", total);
  const double coef = max_norm / (total + 1e-6);
  if (coef < 1.0 || std::isnan(coef))
    for (Var p : ps) p.scale_grad(coef);
  return total;
}

double clip_grad_norm(const NamedParameters& parameters, double max_norm, bool error_if_nonfinite) {
  std::vector<Var> ps;
  ps.reserve(parameters.size());
  for (const auto& np : parameters) ps.push_back(np.second);
  return clip_grad_norm(ps, max_norm, error_if_nonfinite);
}

}  // namespace mograd
