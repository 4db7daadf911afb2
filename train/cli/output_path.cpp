#include "train/cli/output_path.h"

#include "tensor/error.h"
#include "train/io/atomic_file.h"

namespace mograd {

const CLI::Validator& in_existing_directory() {
  // The message is the one the atomic writer would give at write time (atomic_file.h).
  static const CLI::Validator check(
      [](const std::string& path) -> std::string {
        if (path == "-") return {};
        try {
          require_directory_of(path);
        } catch (const Error& e) {
          return e.what();
        }
        return {};
      },
      "PATH", "in an existing directory");
  return check;
}

}  // namespace mograd
