#include "layers/module.h"

#include <fmt/format.h>

#include "tensor/error.h"

namespace mograd {
namespace {

std::string join(const std::string& prefix, const std::string& name) { return prefix.empty() ? name : prefix + "." + name; }

}  // namespace

void Module::check_new_name(const std::string& name) const {
  if (name.empty() || name.find('.') != std::string::npos)
    fail("[module] '{}' is not a valid name (non-empty, no '.')", name);
  auto taken = [&](const auto& list) {
    for (const auto& [n, _] : list)
      if (n == name) return true;
    return false;
  };
  if (taken(params_) || taken(buffers_) || taken(children_)) fail("[module] '{}' is registered twice in {}", name, describe());
}

Var& Module::register_parameter(const std::string& name, Tensor value) {
  check_new_name(name);
  params_.emplace_back(name, Var(std::move(value), true));
  return params_.back().second;
}

Tensor& Module::register_buffer(const std::string& name, Tensor value) {
  check_new_name(name);
  buffers_.emplace_back(name, std::move(value));
  return buffers_.back().second;
}

void Module::add_child(const std::string& name, std::shared_ptr<Module> module) {
  check_new_name(name);
  if (!module) fail("[module] sub-module '{}' is null", name);
  module->train(training_);
  children_.emplace_back(name, std::move(module));
}

std::vector<std::pair<std::string, Var>> Module::named_parameters() const {
  std::vector<std::pair<std::string, Var>> out(params_.begin(), params_.end());
  for (const auto& [cname, child] : children_)
    for (auto& [n, v] : child->named_parameters()) out.emplace_back(join(cname, n), v);
  return out;
}

std::vector<Var> Module::parameters() const {
  std::vector<Var> out;
  for (auto& [n, v] : named_parameters()) out.push_back(v);
  return out;
}

std::vector<std::pair<std::string, Tensor>> Module::named_buffers() const {
  std::vector<std::pair<std::string, Tensor>> out(buffers_.begin(), buffers_.end());
  for (const auto& [cname, child] : children_)
    for (auto& [n, t] : child->named_buffers()) out.emplace_back(join(cname, n), t);
  return out;
}

std::vector<std::pair<std::string, Module*>> Module::named_children() const {
  std::vector<std::pair<std::string, Module*>> out;
  for (const auto& [n, c] : children_) out.emplace_back(n, c.get());
  return out;
}

void Module::train(bool on) {
  training_ = on;
  for (auto& [n, c] : children_) c->train(on);
  on_mode_change();
}

void Module::requires_grad(bool on) {
  for (auto& [n, p] : params_) p.set_requires_grad(on);
  for (auto& [n, c] : children_) c->requires_grad(on);
}

void Module::zero_grad() {
  for (auto& [n, p] : named_parameters()) p.zero_grad();
}

std::int64_t Module::parameter_count() const {
  std::int64_t n = 0;
  for (auto& [name, p] : named_parameters()) n += p.numel();
  return n;
}

void Module::summary_into(std::string& out, const std::string& name, int depth) const {
  out += fmt::format("{:{}}{}{}  ({} parameters)\n", "", 2 * depth, name.empty() ? "" : name + ": ", describe(), parameter_count());
  for (const auto& [n, c] : children_) c->summary_into(out, n, depth + 1);
}

std::string Module::summary() const {
  std::string out;
  summary_into(out, "", 0);
  return out;
}

StateDict Module::state_dict() const {
  StateDict d;
  for (auto& [n, p] : named_parameters()) d[n] = p.value();
  for (auto& [n, b] : named_buffers()) d[n] = b;
  return d;
}

void Module::load_state_dict(const StateDict& state) {
  StateDict mine = state_dict();
  for (const auto& [name, t] : mine) {
    auto it = state.find(name);
    if (it == state.end()) fail("[load_state_dict] '{}' is missing from the saved state", name);
    if (!(it->second.shape() == t.shape()) || it->second.dtype() != t.dtype())
      fail("[load_state_dict] '{}' is {} {} in the saved state, the model has {} {}", name, it->second.shape().str(),
           dtype_name(it->second.dtype()), t.shape().str(), dtype_name(t.dtype()));
  }
  for (const auto& [name, t] : state)
    if (!mine.count(name)) fail("[load_state_dict] the saved state has '{}', which the model does not", name);
  for (auto& [name, t] : mine) t.copy_from(state.at(name));
}

void Module::alias_state_of(const Module& source) {
  const auto check = [&](const std::string& name, const Tensor& mine, const Tensor& theirs) {
    if (!(mine.shape() == theirs.shape()) || mine.dtype() != theirs.dtype())
      fail("[module] alias_state_of: '{}' is {} {} here and {} {} in the source", name, dtype_name(mine.dtype()),
           mine.shape().str(), dtype_name(theirs.dtype()), theirs.shape().str());
  };
  if (params_.size() != source.params_.size() || buffers_.size() != source.buffers_.size() ||
      children_.size() != source.children_.size())
    fail("[module] alias_state_of: {} and {} do not have the same entries", describe(), source.describe());
  for (std::size_t i = 0; i < params_.size(); ++i) {
    auto& [name, p] = params_[i];
    const auto& [source_name, q] = source.params_[i];
    if (name != source_name) fail("[module] alias_state_of: parameter '{}' here, '{}' in the source", name, source_name);
    check(name, p.value(), q.value());
    p.share_value(q.value());
  }
  for (std::size_t i = 0; i < buffers_.size(); ++i) {
    auto& [name, b] = buffers_[i];
    const auto& [source_name, q] = source.buffers_[i];
    if (name != source_name) fail("[module] alias_state_of: buffer '{}' here, '{}' in the source", name, source_name);
    check(name, b, q);
    b = q;
  }
  for (std::size_t i = 0; i < children_.size(); ++i) {
    if (children_[i].first != source.children_[i].first)
      fail("[module] alias_state_of: sub-module '{}' here, '{}' in the source", children_[i].first,
           source.children_[i].first);
    children_[i].second->alias_state_of(*source.children_[i].second);
  }
}

}  // namespace mograd
