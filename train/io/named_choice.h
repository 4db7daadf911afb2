#pragma once
// Enums spelled by a table of names, as configs and the command line write them (the
// cleaner's variants, the GAN's guidance): the table's order is the enum's.
#include <span>
#include <string>

#include "tensor/error.h"

namespace mograd {

// The enum whose name is `name`; otherwise fails "[who] unknown what 'name' (expected a, b
// or c)".
template <class Enum>
Enum choice_from_name(const std::string& name, std::span<const char* const> names, const char* who, const char* what) {
  std::string expected;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (name == names[i]) return static_cast<Enum>(i);
    expected += i == 0 ? "" : i + 1 == names.size() ? " or " : ", ";
    expected += names[i];
  }
  fail("[{}] unknown {} '{}' (expected {})", who, what, name, expected);
}

}  // namespace mograd
