#include "train/report/machine.h"

#include <array>
#include <cstdio>
#include <ctime>
#include <thread>

#include "mograd_build_commit.h"  // generated at build time (cmake/build_commit.cmake)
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
  m.commit = MOGRAD_BUILD_COMMIT;
  return m;
}

std::string build_version() { return std::string(MOGRAD_VERSION) + ", commit " + MOGRAD_BUILD_COMMIT; }

}  // namespace mograd::report
