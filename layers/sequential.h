#pragma once
// Sequential: UnaryModules applied in order, registered as children "0", "1", ... so that
// parameter names read "blocks.0.weight" as in PyTorch. ModuleList: the same numbering for
// modules that the owner calls itself (no forward of its own).
#include <memory>
#include <utility>
#include <vector>

#include "layers/module.h"

namespace mograd {

class Sequential : public UnaryModule {
 public:
  Sequential() = default;
  explicit Sequential(std::vector<std::shared_ptr<UnaryModule>> modules);

  // Appends a module; returns it.
  template <class M> std::shared_ptr<M> add(std::shared_ptr<M> module) {
    register_module(std::to_string(modules_.size()), module);
    modules_.push_back(module);
    return module;
  }
  // Constructs and appends a module of type M.
  template <class M, class... Args> std::shared_ptr<M> emplace(Args&&... args) {
    return add(std::make_shared<M>(std::forward<Args>(args)...));
  }

  Var forward(const Var& x) override;
  std::string describe() const override;

  std::size_t size() const { return modules_.size(); }
  bool empty() const { return modules_.empty(); }
  UnaryModule& operator[](std::size_t i) const;  // throws when out of range

 private:
  std::vector<std::shared_ptr<UnaryModule>> modules_;
};

class ModuleList : public Module {
 public:
  template <class M> std::shared_ptr<M> add(std::shared_ptr<M> module) {
    register_module(std::to_string(size_), module);
    ++size_;
    return module;
  }
  std::size_t size() const { return size_; }
  std::string describe() const override;

 private:
  std::size_t size_ = 0;
};

}  // namespace mograd
