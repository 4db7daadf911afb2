#include "train/report/text_file.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "tensor/error.h"

namespace mograd::report {

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text_file(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out.flush()) fail("[repro] cannot write {}", temporary);
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) fail("[repro] cannot rename {} to {}", temporary, path);
}

}  // namespace mograd::report
