#include "train/models/group_net.h"

#include "tensor/error.h"

namespace mograd {

const char* editing_method_name(EditingMethod method) {
  switch (method) {
    case EditingMethod::regressor: return "regressor";
    case EditingMethod::ours: return "ours";
    case EditingMethod::holden: return "holden";
  }
  return "?";
}

EditingMethod parse_editing_method(std::string_view name) {
  for (EditingMethod m : {EditingMethod::regressor, EditingMethod::ours, EditingMethod::holden})
    if (name == editing_method_name(m)) return m;
  fail("unknown output '{}' (expected regressor, ours or holden)", name);
}

}  // namespace mograd
