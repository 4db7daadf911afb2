#include "train/io/atomic_file.h"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fmt/format.h>
#include <unistd.h>

#include "tensor/error.h"

namespace mograd {
namespace {

long crash_at() {
  static const long k = [] {
    const char* v = std::getenv("MOGRAD_CRASH_AT_WRITE");
    return v ? std::strtol(v, nullptr, 10) : 0L;
  }();
  return k;
}

// "<target>.tmp.<pid>" files of processes that no longer run: leftovers of a killed write.
void remove_stale_temporaries(const std::string& target) {
  namespace fs = std::filesystem;
  const fs::path t(target);
  const std::string prefix = t.filename().string() + ".tmp.";
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(t.parent_path().empty() ? "." : t.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (!name.starts_with(prefix)) continue;
    char* end = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &end, 10);
    if (pid <= 0 || *end != '\0' || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove(e.path(), ec);
  }
}

}  // namespace

void require_directory_of(const std::string& target) {
  const std::string dir = std::filesystem::path(target).parent_path().string();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec)) fail("{}: the directory {} does not exist", target, dir);
}

std::string temporary_path(const std::string& target) { return fmt::format("{}.tmp.{}", target, ::getpid()); }

void crash_point() {
  static long count = 0;
  if (crash_at() > 0 && ++count == crash_at()) std::raise(SIGKILL);
}

void commit_temporary(const std::string& tmp, const std::string& target) {
  crash_point();
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    const int e = errno;
    if (fd >= 0) ::close(fd);
    std::remove(tmp.c_str());
    fail("{}: could not flush {} to disk: {}", target, tmp, std::strerror(e));
  }
  ::close(fd);
  crash_point();
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    fail("{}: could not replace it with {}: {}", target, tmp, std::strerror(e));
  }
  crash_point();
  const std::string dir = std::filesystem::path(target).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  remove_stale_temporaries(target);
}

}  // namespace mograd
