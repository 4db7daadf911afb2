#include "train/cli/repro_invoke.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fcntl.h>
#include <unistd.h>

#include "tensor/error.h"

namespace mograd {

StdoutToFile::StdoutToFile(const std::string& path) {
  std::fflush(stdout);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) fail("[repro] cannot open the step log {} for writing", path);
  saved_fd_ = ::dup(STDOUT_FILENO);
  ::dup2(fd, STDOUT_FILENO);
  ::close(fd);
}

StdoutToFile::~StdoutToFile() {
  std::fflush(stdout);
  ::dup2(saved_fd_, STDOUT_FILENO);
  ::close(saved_fd_);
}

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double seconds_since(double start) { return steady_seconds() - start; }

std::string joined_words(const std::vector<std::string>& words) {
  std::string s;
  for (const std::string& w : words) s += (s.empty() ? "" : " ") + w;
  return s;
}

void step_failed(const std::vector<std::string>& words, const std::string& log_path, const std::string& why) {
  fail("[repro] step 'mograd {}' failed ({}); its output is in {}", joined_words(words), why, log_path);
}

void parse_words(CLI::App& app, const std::vector<std::string>& words, const std::string& log_path) {
  std::vector<std::string> reversed(words.rbegin(), words.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    step_failed(words, log_path, std::string("bad arguments: ") + e.what());
  }
}

}  // namespace mograd
