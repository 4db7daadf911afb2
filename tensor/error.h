#pragma once
// One exception type for every user-facing error. Messages start with the op's
// name in brackets and give the shapes involved: "[matmul] inner dimensions differ: [2, 3] and [4, 5]".
#include <fmt/format.h>
#include <stdexcept>
#include <string>

namespace mograd {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <class... Args>
[[noreturn]] void fail(fmt::format_string<Args...> f, Args&&... args) {
  throw Error(fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace mograd
