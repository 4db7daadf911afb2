#include "train/io/text_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "tensor/error.h"
#include "train/io/atomic_file.h"

namespace mograd {

void write_text_atomically(const std::string& path, std::string_view text) {
  require_directory_of(path);
  const std::string tmp = temporary_path(path);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail("{}: cannot create {} (does the directory exist?): {}", path, tmp, std::strerror(errno));
  bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  ok = std::fflush(f) == 0 && ok;
  const int saved = errno;
  ok = std::fclose(f) == 0 && ok;
  if (!ok) {
    std::remove(tmp.c_str());
    fail("{}: could not write {}: {}", path, tmp, std::strerror(saved ? saved : errno));
  }
  commit_temporary(tmp, path);
}

}  // namespace mograd
