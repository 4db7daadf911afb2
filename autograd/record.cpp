#include "autograd/record.h"

namespace mograd {

bool should_record(std::span<const Var> inputs) {
  if (!grad_enabled()) return false;
  for (const Var& v : inputs)
    if (v.requires_grad()) return true;
  return false;
}

}  // namespace mograd
