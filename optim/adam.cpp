#include "optim/adam.h"

#include <cmath>

#include "optim/fused.h"

namespace mograd {
namespace {

void check_adam_options(const char* kind, double beta1, double beta2, double eps, double weight_decay) {
  if (!(beta1 >= 0 && beta1 < 1)) fail("[{}] invalid beta1 {}: expected 0 <= beta1 < 1", kind, beta1);
  if (!(beta2 >= 0 && beta2 < 1)) fail("[{}] invalid beta2 {}: expected 0 <= beta2 < 1", kind, beta2);
  if (!std::isfinite(eps) || eps < 0) fail("[{}] invalid eps {}: expected eps >= 0", kind, eps);
  if (!std::isfinite(weight_decay) || weight_decay < 0)
    fail("[{}] invalid weight_decay {}: expected weight_decay >= 0", kind, weight_decay);
}

struct AdamStep {
  double beta1, beta2, eps;
  double coupled_decay;  // added to the gradient (Adam), or 0
  double shrink;         // the parameter's factor before the update (AdamW), or 1
  double step_size;      // lr / (1 − β1^t)
  double bc2_sqrt;       // √(1 − β2^t)
};

template <class T> void adam_update(Tensor& param, const Tensor& grad, Tensor& exp_avg, Tensor& exp_avg_sq, const AdamStep& c) {
  using optim_detail::ExactSqrt;
  T* p = param.data<T>();
  const T* g = grad.data<T>();
  T* m = exp_avg.data<T>();
  T* v = exp_avg_sq.data<T>();
  const T b1 = T(c.beta1), b2 = T(c.beta2), one_b1 = T(1 - c.beta1), one_b2 = T(1 - c.beta2);
  const T wd = T(c.coupled_decay), shrink = T(c.shrink), step_size = T(c.step_size), bc2_sqrt = T(c.bc2_sqrt),
          eps = T(c.eps);
  const bool coupled = c.coupled_decay != 0, decoupled = c.shrink != 1;
  optim_detail::for_each_block(param.numel(), [&](std::int64_t s, std::int64_t n) {
    Segment<T> P(p + s, n), M(m + s, n), V(v + s, n);
    ConstSegment<T> G(g + s, n);
    if (decoupled) P *= shrink;
    // The moments from the gradient expression d (G, or G + wd·P before P moves).
    auto moments = [&](const auto& d) {
      M = b1 * M + one_b1 * d;
      V = b2 * V + one_b2 * d.square();
    };
    if (coupled) moments(G + wd * P);
    else moments(G);
    P -= step_size * M / (V.unaryExpr(ExactSqrt{}) / bc2_sqrt + eps);
  });
}

}  // namespace

Adam::Adam(NamedParameters params, AdamOptions o)
    : Adam("adam", std::move(params), o.lr, o.beta1, o.beta2, o.eps, o.weight_decay, false) {}

Adam::Adam(const char* kind, NamedParameters params, double lr, double beta1, double beta2, double eps,
           double weight_decay, bool decoupled)
    : Optimizer(kind, std::move(params), lr, {"exp_avg", "exp_avg_sq"}),
      beta1_(beta1), beta2_(beta2), eps_(eps), weight_decay_(weight_decay), decoupled_(decoupled) {
  check_adam_options(kind, beta1, beta2, eps, weight_decay);
}

void Adam::update(Tensor& param, const Tensor& grad, std::span<Tensor> buffers, std::int64_t step) {
  const double t = static_cast<double>(step);
  AdamStep c;
  c.beta1 = beta1_;
  c.beta2 = beta2_;
  c.eps = eps_;
  c.coupled_decay = decoupled_ ? 0.0 : weight_decay_;
  c.shrink = decoupled_ ? 1.0 - lr() * weight_decay_ : 1.0;
  c.step_size = lr() / (1.0 - std::pow(beta1_, t));
  c.bc2_sqrt = std::sqrt(1.0 - std::pow(beta2_, t));
  dispatch(param.dtype(), [&](auto tag) { adam_update<decltype(tag)>(param, grad, buffers[0], buffers[1], c); });
}

AdamW::AdamW(NamedParameters params, AdamWOptions o)
    : Adam("adamw", std::move(params), o.lr, o.beta1, o.beta2, o.eps, o.weight_decay, true) {}

}  // namespace mograd
