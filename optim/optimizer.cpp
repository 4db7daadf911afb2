#include "optim/optimizer.h"

#include <cmath>
#include <set>

#include "autograd/node.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

Optimizer::Optimizer(std::string kind, NamedParameters params, double lr, std::vector<std::string> buffer_names)
    : kind_(std::move(kind)), params_(std::move(params)), buffer_names_(std::move(buffer_names)), lr_(0.0) {
  set_lr(lr);
  std::set<std::string> names;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const auto& [name, p] = params_[i];
    if (name.empty()) fail("[{}] parameter {} has an empty name", kind_, i);
    if (!p.defined()) fail("[{}] parameter '{}' is undefined", kind_, name);
    if (!p.is_leaf()) fail("[{}] parameter '{}' is computed by '{}': only leaves can be optimised", kind_, name, p.grad_fn()->name());
    if (!names.insert(name).second) fail("[{}] two parameters are named '{}'", kind_, name);
    for (std::size_t j = 0; j < i; ++j)
      if (params_[j].second.same(p)) fail("[{}] '{}' and '{}' are the same parameter", kind_, params_[j].first, name);
  }
  buffers_.resize(params_.size());
  param_steps_.assign(params_.size(), 0);
  for (std::size_t i = 0; i < params_.size(); ++i)
    for (std::size_t b = 0; b < buffer_names_.size(); ++b)
      buffers_[i].push_back(Tensor::zeros(params_[i].second.shape(), params_[i].second.dtype()));
}

void Optimizer::set_lr(double lr) {
  if (!std::isfinite(lr) || lr < 0) fail("[{}] invalid learning rate {}: expected a finite lr >= 0", kind_, lr);
  lr_ = lr;
}

void Optimizer::step() {
  NoGradGuard no_grad;
  // Check every gradient first: a bad one must not leave the model half updated.
  std::vector<std::size_t> active;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const auto& [name, p] = params_[i];
    if (!p.requires_grad() || !p.grad().defined()) continue;
    const Tensor& g = p.grad().value();
    if (!(g.shape() == p.shape()) || g.dtype() != p.dtype())
      fail("[{}] step: the gradient of '{}' is {} {}, the parameter is {} {}", kind_, name, g.shape().str(),
           dtype_name(g.dtype()), p.shape().str(), dtype_name(p.dtype()));
    active.push_back(i);
  }
  for (std::size_t i : active) {
    Tensor value = params_[i].second.value();  // shares the parameter's storage
    Tensor grad = params_[i].second.grad().value();
    // An update writes the parameter while it reads the gradient: never let them alias.
    if (grad.shares_storage(value)) grad = grad.clone();
    update(value, grad, buffers_[i], ++param_steps_[i]);
  }
  ++steps_;
}

void Optimizer::zero_grad() {
  for (auto& [name, p] : params_) p.zero_grad();
}

std::int64_t Optimizer::parameter_steps(const std::string& name) const {
  for (std::size_t i = 0; i < params_.size(); ++i)
    if (params_[i].first == name) return param_steps_[i];
  fail("[{}] no parameter named '{}'", kind_, name);
}

StateDict Optimizer::state_dict() const {
  StateDict d;
  d[kind_ + ".lr"] = state_scalar(lr_);
  d[kind_ + ".steps"] = state_scalar(static_cast<double>(steps_));
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const std::string& name = params_[i].first;
    d[kind_ + ".step." + name] = state_scalar(static_cast<double>(param_steps_[i]));
    for (std::size_t b = 0; b < buffer_names_.size(); ++b) d[kind_ + "." + buffer_names_[b] + "." + name] = buffers_[i][b];
  }
  return d;
}

void Optimizer::load_state_dict(const StateDict& state) {
  check_state_dict(kind_.c_str(), state_dict(), state);
  // Read and validate every entry before changing anything.
  const double lr = read_state_scalar(state, kind_ + ".lr");
  if (!std::isfinite(lr) || lr < 0) fail("[{}] load_state_dict: '{}.lr' holds {}, not a finite lr >= 0", kind_, kind_, lr);
  const std::int64_t steps = read_state_count(state, kind_ + ".steps", kind_.c_str());
  std::vector<std::int64_t> param_steps(params_.size());
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const std::string name = kind_ + ".step." + params_[i].first;
    param_steps[i] = read_state_count(state, name, kind_.c_str());
    if (param_steps[i] > steps)
      fail("[{}] load_state_dict: '{}' holds {}, more than '{}.steps' ({}): a parameter is updated at most "
           "once a step",
           kind_, name, param_steps[i], kind_, steps);
  }
  for (std::size_t i = 0; i < params_.size(); ++i)
    for (std::size_t b = 0; b < buffer_names_.size(); ++b)
      check_buffer(kind_ + "." + buffer_names_[b] + "." + params_[i].first, state, buffer_is_non_negative(b));

  lr_ = lr;
  steps_ = steps;
  param_steps_ = std::move(param_steps);
  for (std::size_t i = 0; i < params_.size(); ++i)
    for (std::size_t b = 0; b < buffer_names_.size(); ++b) {
      const Tensor& saved = state.at(kind_ + "." + buffer_names_[b] + "." + params_[i].first);
      if (saved.raw() != buffers_[i][b].raw()) buffers_[i][b].copy_from(saved);  // loading its own state_dict()
    }
}

void Optimizer::check_buffer(const std::string& name, const StateDict& state, bool non_negative) const {
  const Tensor& t = state.at(name);
  const auto [i, value] = first_non_finite(t);
  if (i >= 0)
    fail("[{}] load_state_dict: '{}' holds {} at element {} of {}, expected finite values", kind_, name, value, i,
         t.numel());
  if (non_negative) {
    const Tensor f64 = t.to(Dtype::f64);
    const double* v = f64.data<double>();
    for (std::int64_t k = 0; k < f64.numel(); ++k)
      if (v[k] < 0)
        fail("[{}] load_state_dict: '{}' holds {} at element {} of {}, expected values >= 0 (a mean of squares)",
             kind_, name, v[k], k, t.numel());
  }
}

// --- state-dict helpers ----------------------------------------------------------------

Tensor state_scalar(double value) { return Tensor::scalar(value, Dtype::f64); }

double read_state_scalar(const StateDict& state, const std::string& name) {
  auto it = state.find(name);
  if (it == state.end()) fail("[state_dict] '{}' is missing", name);
  return it->second.item();
}

std::int64_t read_state_count(const StateDict& state, const std::string& name, const char* who) {
  const double v = read_state_scalar(state, name);
  // 2^53: every integer below it is exact in a double.
  if (!(v >= 0) || v != std::floor(v) || v > 9007199254740992.0)
    fail("[{}] load_state_dict: '{}' holds {}, not a count (a non-negative integer)", who, name, v);
  return static_cast<std::int64_t>(v);
}

void check_state_dict(const char* who, const StateDict& expected, const StateDict& given) {
  for (const auto& [name, t] : expected) {
    auto it = given.find(name);
    if (it == given.end()) fail("[{}] load_state_dict: '{}' is missing from the saved state", who, name);
    const Tensor& s = it->second;
    if (!s.defined()) fail("[{}] load_state_dict: '{}' is an undefined tensor in the saved state", who, name);
    if (!(s.shape() == t.shape()) || s.dtype() != t.dtype())
      fail("[{}] load_state_dict: '{}' is {} {} in the saved state, expected {} {}", who, name, s.shape().str(),
           dtype_name(s.dtype()), t.shape().str(), dtype_name(t.dtype()));
  }
  for (const auto& [name, t] : given)
    if (!expected.count(name)) fail("[{}] load_state_dict: the saved state has '{}', which is not part of this state", who, name);
}

}  // namespace mograd
