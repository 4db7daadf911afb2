#include "train/loop/progress.h"

#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <unistd.h>

namespace mograd {

Progress::Progress(bool quiet, double plain_interval_s)
    : quiet_(quiet),
      terminal_(isatty(fileno(stdout)) != 0),
      plain_interval_s_(plain_interval_s),
      last_(std::chrono::steady_clock::now() - std::chrono::hours(1)) {}

void Progress::update(const std::string& text) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  // A terminal redraws at most 5 times a second; a log gets a line now and then.
  if (since < (terminal_ ? 0.2 : plain_interval_s_)) return;
  last_ = now;
  if (terminal_) {
    fmt::print("\r\033[K{}", text);
    transient_open_ = true;
  } else {
    fmt::print("{}\n", text);
  }
  std::fflush(stdout);
}

void Progress::line(const std::string& text) {
  if (quiet_) return;
  if (transient_open_) fmt::print("\r\033[K");
  transient_open_ = false;
  fmt::print("{}\n", text);
  std::fflush(stdout);
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) return fmt::format("{:.1f}s", seconds);
  const auto total = static_cast<long long>(std::llround(seconds));
  if (total < 3600) return fmt::format("{}m{:02}s", total / 60, total % 60);
  return fmt::format("{}h{:02}m", total / 3600, (total % 3600) / 60);
}

std::string format_rate(double per_second) {
  if (!std::isfinite(per_second)) return "?";
  if (per_second >= 1e6) return fmt::format("{:.2f}M", per_second / 1e6);
  if (per_second >= 1e3) return fmt::format("{:.1f}k", per_second / 1e3);
  return fmt::format("{:.0f}", per_second);
}

}  // namespace mograd
