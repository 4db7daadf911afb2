#include "autograd/var.h"

#include <vector>

#include "autograd/node.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

thread_local bool t_grad_enabled = true;
// While a VarImpl destructor is unwinding a graph, nodes to release are queued here
// instead of being destroyed recursively.
thread_local std::vector<std::shared_ptr<Node>>* t_release_queue = nullptr;

const Var& undefined_var() {
  static const Var v;
  return v;
}

}  // namespace

VarImpl::~VarImpl() {
  if (!grad_fn) return;
  if (t_release_queue) {
    t_release_queue->push_back(std::move(grad_fn));
    return;
  }
  std::vector<std::shared_ptr<Node>> queue;
  t_release_queue = &queue;
  queue.push_back(std::move(grad_fn));
  while (!queue.empty()) {
    std::shared_ptr<Node> node = std::move(queue.back());
    queue.pop_back();
    node.reset();  // its inputs' destructors push their own nodes onto the queue
  }
  t_release_queue = nullptr;
}

Var::Var(Tensor value, bool requires_grad) : impl_(std::make_shared<VarImpl>(std::move(value), requires_grad)) {}

const Tensor& Var::value() const {
  if (!impl_) throw Error("[var] use of an undefined Var");
  return impl_->value;
}

bool Var::requires_grad() const { return impl_ && impl_->requires_grad; }

Var& Var::set_requires_grad(bool on) {
  if (!is_leaf()) fail("[var] set_requires_grad on a Var computed by '{}': only leaves can be marked", impl_->grad_fn->name());
  impl_->requires_grad = on;
  return *this;
}

bool Var::is_leaf() const { return impl_ && !impl_->grad_fn; }

const std::shared_ptr<Node>& Var::grad_fn() const {
  static const std::shared_ptr<Node> none;
  return impl_ ? impl_->grad_fn : none;
}

const Var& Var::grad() const { return impl_ ? impl_->grad : undefined_var(); }

void Var::zero_grad() {
  if (impl_) impl_->grad = Var();
}

void Var::accumulate_grad(const Tensor& g) {
  if (!is_leaf()) fail("[var] accumulate_grad on a Var that is not a leaf");
  if (!(g.shape() == value().shape()) || g.dtype() != value().dtype())
    fail("[var] accumulate_grad: a {} {} gradient for a {} {} leaf", dtype_name(g.dtype()), g.shape().str(),
         dtype_name(dtype()), shape().str());
  impl_->grad = impl_->grad.defined() ? Var(add(impl_->grad.value(), g)) : Var(g);
}

void Var::scale_grad(double factor) {
  if (!is_leaf()) fail("[var] scale_grad on a Var that is not a leaf");
  if (impl_->grad.defined()) impl_->grad = Var(mul_scalar(impl_->grad.value(), factor));
}

void Var::share_value(const Tensor& t) {
  if (!is_leaf()) fail("[var] share_value on a Var that is not a leaf");
  if (!(t.shape() == value().shape()) || t.dtype() != value().dtype())
    fail("[var] share_value: a {} {} value for a {} {} leaf", dtype_name(t.dtype()), t.shape().str(), dtype_name(dtype()),
         shape().str());
  impl_->value = t;
}

Var make_result(Tensor value, std::shared_ptr<Node> node) {
  Var v(std::move(value), true);
  v.impl_->grad_fn = std::move(node);
  return v;
}

Var share(VarImpl* impl) {
  Var v;
  v.impl_ = impl->shared_from_this();
  return v;
}

bool grad_enabled() { return t_grad_enabled; }

GradModeGuard::GradModeGuard(bool enabled) : previous_(t_grad_enabled) { t_grad_enabled = enabled; }
GradModeGuard::~GradModeGuard() { t_grad_enabled = previous_; }

}  // namespace mograd
