#include "train/report/text_file.h"

#include <fstream>
#include <sstream>

namespace mograd::report {

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace mograd::report
