#include "layers/sequential.h"

#include <fmt/format.h>

namespace mograd {

Sequential::Sequential(std::vector<std::shared_ptr<UnaryModule>> modules) {
  for (auto& m : modules) add(std::move(m));
}

Var Sequential::forward(const Var& x) {
  Var y = x;
  for (auto& m : modules_) y = m->forward(y);
  return y;
}

std::string Sequential::describe() const { return fmt::format("Sequential({} modules)", modules_.size()); }

UnaryModule& Sequential::operator[](std::size_t i) const {
  if (i >= modules_.size()) fail("[Sequential] index {} out of range for {} modules", i, modules_.size());
  return *modules_[i];
}

std::string ModuleList::describe() const { return fmt::format("ModuleList({} modules)", size_); }

}  // namespace mograd
