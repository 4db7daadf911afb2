#include "train/io/atomic_file.h"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tensor/error.h"
#include "train/io/file_kind.h"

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

// Where `target`'s symbolic links lead, link by link (a dangling link included: the new file
// goes where it points). Relative links are read from the link's own directory.
std::string follow_links(const std::string& target) {
  namespace fs = std::filesystem;
  fs::path p(target);
  for (int hops = 0; hops < 40; ++hops) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(p, ec))) return p.string();
    const fs::path next = fs::read_symlink(p, ec);
    if (ec) fail("{}: cannot read the symbolic link {}: {}", target, p.string(), ec.message());
    p = next.is_absolute() ? next : p.parent_path() / next;
  }
  fail("{}: too many levels of symbolic links", target);
}

// Copies `tmp` into the device or FIFO `dest` through one descriptor, every write checked:
// /dev/full's "No space left on device" is an error, not a silent loss.
void copy_into(const std::string& tmp, const std::string& dest, const std::string& target) {
  const int in = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  const int out = in < 0 ? -1 : ::open(dest.c_str(), O_WRONLY | O_CLOEXEC);
  int error = (in < 0 || out < 0) ? errno : 0;
  char buffer[1 << 16];
  for (ssize_t got = 0; error == 0 && (got = ::read(in, buffer, sizeof buffer)) != 0;) {
    if (got < 0) error = errno;
    for (ssize_t done = 0; error == 0 && done < got;) {
      const ssize_t put = ::write(out, buffer + done, static_cast<std::size_t>(got - done));
      if (put < 0 && errno != EINTR) error = errno;
      done += put > 0 ? put : 0;
    }
  }
  if (out >= 0 && ::close(out) != 0 && error == 0) error = errno;
  if (in >= 0) ::close(in);
  std::remove(tmp.c_str());
  if (error != 0) fail("{}: could not write: {}", target, std::strerror(error));
}

void replace_with(const std::string& tmp, const std::string& dest, const std::string& target) {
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
  if (std::rename(tmp.c_str(), dest.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    fail("{}: could not replace it with {}: {}", target, tmp, std::strerror(e));
  }
  crash_point();
  const std::string dir = std::filesystem::path(dest).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  remove_stale_temporaries(dest);
}

}  // namespace

OutputDestination output_destination(const std::string& target) {
  struct stat st {};
  if (::stat(target.c_str(), &st) != 0) return {follow_links(target), false};
  if (S_ISREG(st.st_mode)) return {follow_links(target), false};
  if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) return {target, true};
  fail("{}: is {}: refusing to write over it (give a file's path)", target, file_kind(st.st_mode));
}

void require_directory_of(const std::string& target) {
  const std::string dir = std::filesystem::path(output_destination(target).path).parent_path().string();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec)) fail("{}: the directory {} does not exist", target, dir);
}

void require_replaceable(const std::string& target, std::string_view why) {
  if (output_destination(target).in_place)
    fail("{}: is a device or a FIFO, not a file: refusing to write it here ({})", target, why);
}

std::string temporary_path(const std::string& target) {
  const OutputDestination d = output_destination(target);
  if (!d.in_place) return fmt::format("{}.tmp.{}", d.path, ::getpid());
  // A device's directory (/dev) is no place for a file: the whole output is made in the
  // temporary directory, then copied in.
  const std::string name = std::filesystem::path(target).filename().string();
  return (std::filesystem::temp_directory_path() / fmt::format("mograd.{}.tmp.{}", name, ::getpid())).string();
}

void crash_point() {
  static long count = 0;
  if (crash_at() > 0 && ++count == crash_at()) std::raise(SIGKILL);
}

void commit_temporary(const std::string& tmp, const std::string& target) {
  const OutputDestination d = output_destination(target);
  if (d.in_place)
    copy_into(tmp, d.path, target);
  else
    replace_with(tmp, d.path, target);
}

}  // namespace mograd
