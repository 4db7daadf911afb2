#include "optim/sgd.h"

#include <cmath>

#include "optim/fused.h"

namespace mograd {
namespace {

std::vector<std::string> sgd_buffers(const SGDOptions& o) {
  if (!std::isfinite(o.momentum) || o.momentum < 0) fail("[sgd] invalid momentum {}: expected momentum >= 0", o.momentum);
  if (!std::isfinite(o.dampening)) fail("[sgd] invalid dampening {}", o.dampening);
  if (!std::isfinite(o.weight_decay) || o.weight_decay < 0)
    fail("[sgd] invalid weight_decay {}: expected weight_decay >= 0", o.weight_decay);
  if (o.nesterov && (o.momentum <= 0 || o.dampening != 0))
    fail("[sgd] nesterov momentum needs momentum > 0 and dampening 0 (momentum {}, dampening {})", o.momentum, o.dampening);
  if (o.momentum == 0) return {};
  return {"momentum_buffer"};
}

template <class T>
void sgd_update(Tensor& param, const Tensor& grad, Tensor* buffer, bool first, const SGDOptions& o, double lr) {
  using optim_detail::for_each_block;
  T* p = param.data<T>();
  const T* g = grad.data<T>();
  T* b = buffer ? buffer->data<T>() : nullptr;
  const T wd = T(o.weight_decay), mom = T(o.momentum), keep = T(1 - o.dampening), step = T(lr);
  const bool decay = o.weight_decay != 0;
  for_each_block(param.numel(), [&](std::int64_t s, std::int64_t n) {
    Segment<T> P(p + s, n);
    ConstSegment<T> G(g + s, n);
    // d: the gradient with weight decay, as an expression (no temporary).
    auto run = [&](const auto& d) {
      if (!b) {
        P -= step * d;
        return;
      }
      Segment<T> B(b + s, n);
      if (first) B = d;
      else B = mom * B + keep * d;
      if (o.nesterov) P -= step * (d + mom * B);
      else P -= step * B;
    };
    if (decay) run(G + wd * P);
    else run(G);
  });
}

}  // namespace

SGD::SGD(NamedParameters params, SGDOptions options)
    : Optimizer("sgd", std::move(params), options.lr, sgd_buffers(options)), options_(options) {}

void SGD::update(Tensor& param, const Tensor& grad, std::span<Tensor> buffers, std::int64_t step) {
  Tensor* buffer = buffers.empty() ? nullptr : &buffers[0];
  dispatch(param.dtype(), [&](auto tag) {
    sgd_update<decltype(tag)>(param, grad, buffer, step == 1, options_, lr());
  });
}

}  // namespace mograd
