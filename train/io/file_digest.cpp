#include "train/io/file_digest.h"

#include <cstdint>
#include <fmt/format.h>
#include <fstream>
#include <vector>

#include "tensor/error.h"

namespace mograd {

std::string file_digest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("{}: cannot be read (to compare it across ranks)", path);
  std::uint64_t h = 14695981039346656037ULL, size = 0;
  std::vector<char> buf(1 << 16);
  while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0) {
    const auto n = static_cast<std::size_t>(in.gcount());
    for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(buf[i])) * 1099511628211ULL;
    size += n;
  }
  if (in.bad()) fail("{}: read error (while comparing it across ranks)", path);
  return fmt::format("{} bytes, fnv1a {:016x}", size, h);
}

}  // namespace mograd
