#pragma once
// How ops join the graph. An op computes its value with tensor kernels, then calls
// record() with a backward written beside it:
//
//   Var exp(const Var& x) {
//     return record("exp", exp(x.value()), {x},
//                   [](const GradContext& c) { return grads(c.grad * c.output); });
//   }
//
// When gradients are disabled or no input requires them, nothing is recorded and the
// result is a constant.
#include <initializer_list>
#include <optional>
#include <span>
#include <utility>

#include "autograd/node.h"

namespace mograd {

// True when ops called now must record: gradients enabled and some input requires them.
bool should_record(std::span<const Var> inputs);

template <class Backward> class LambdaNode final : public Node {
 public:
  LambdaNode(const char* name, std::vector<Var> inputs, bool higher_order, Backward fn)
      : Node(name, std::move(inputs), higher_order), fn_(std::move(fn)) {}
  std::vector<Var> backward(const GradContext& ctx) override { return (*fn_)(ctx); }

 private:
  void release_saved() override { fn_.reset(); }
  std::optional<Backward> fn_;
};

// Records an op whose backward is built from differentiable Var ops (any order).
template <class Backward> Var record(const char* name, Tensor value, std::vector<Var> inputs, Backward&& backward) {
  if (!should_record(inputs)) return Var(std::move(value));
  auto node = std::make_shared<LambdaNode<std::decay_t<Backward>>>(name, std::move(inputs), true, std::forward<Backward>(backward));
  return make_result(std::move(value), std::move(node));
}

// The same for a fixed list of inputs: nothing is allocated when nothing is recorded (no-grad
// evaluation, and every op inside a first-order backward pass).
template <class Backward>
Var record(const char* name, Tensor value, std::initializer_list<Var> inputs, Backward&& backward) {
  if (!should_record(std::span(inputs.begin(), inputs.size()))) return Var(std::move(value));
  return record(name, std::move(value), std::vector<Var>(inputs), std::forward<Backward>(backward));
}

// Records a fused op whose backward works on plain tensors. Its gradient is first-order
// only: the engine raises an error naming the op if a second-order gradient reaches it.
// `backward(ctx)` returns one Tensor per input (undefined where not needed).
template <class Backward>
Var record_first_order(const char* name, Tensor value, std::vector<Var> inputs, Backward&& backward) {
  if (!should_record(inputs)) return Var(std::move(value));
  auto adapter = [fn = std::forward<Backward>(backward)](const GradContext& ctx) {
    std::vector<Tensor> ts = fn(ctx);
    std::vector<Var> out;
    out.reserve(ts.size());
    for (Tensor& t : ts) out.push_back(t.defined() ? Var(std::move(t)) : Var());
    return out;
  };
  auto node = std::make_shared<LambdaNode<decltype(adapter)>>(name, std::move(inputs), false, std::move(adapter));
  return make_result(std::move(value), std::move(node));
}

// Shorthand for backward functions: grads(a, b) builds the returned vector.
template <class... Vs> std::vector<Var> grads(Vs&&... vs) { return {std::forward<Vs>(vs)...}; }

}  // namespace mograd
