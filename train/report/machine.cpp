#include "train/report/machine.h"

#include <array>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <thread>

#include "tensor/parallel.h"

namespace mograd::report {
namespace {

// The first line a shell command prints, "" when it fails.
std::string first_line_of(const std::string& command) {
  std::FILE* p = ::popen((command + " 2>/dev/null").c_str(), "r");
  if (!p) return {};
  std::array<char, 512> buf{};
  std::string out = std::fgets(buf.data(), buf.size(), p) ? buf.data() : "";
  ::pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

Machine describe_machine() {
  Machine m;
  m.cpu = first_line_of("lscpu | sed -n 's/^Model name: *//p'");
  if (m.cpu.empty()) m.cpu = "unknown (lscpu gave no model name)";
  m.cores = std::thread::hardware_concurrency();
  m.threads = num_threads();
  std::array<char, 64> date{};
  const std::time_t now = std::time(nullptr);
  std::strftime(date.data(), date.size(), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  m.date_utc = date.data();
  // The source tree this binary was built from (its path is compiled in); a copied binary
  // or a tarball has no commit to give.
  const std::string source = std::filesystem::path(__FILE__).parent_path().string();
  m.commit = first_line_of("git -C '" + source + "' rev-parse --short HEAD");
  if (!m.commit.empty() && !first_line_of("git -C '" + source + "' status --porcelain --untracked-files=no").empty())
    m.commit += " (with uncommitted changes)";
  if (m.commit.empty()) m.commit = "unknown";
  return m;
}

}  // namespace mograd::report
