#pragma once
// Progress of long work: one line that rewrites itself on a terminal, plain lines (at most
// one every `plain_interval` seconds, plus every final line) when stdout is a file or a pipe.
#include <chrono>
#include <string>

namespace mograd {

class Progress {
 public:
  explicit Progress(bool quiet = false, double plain_interval_s = 15.0);
  // A transient status ("epoch 3/20  batch 12/40  loss 0.0132  48k frames/s  ~2m left").
  void update(const std::string& line);
  // A line that stays (an epoch summary); ends any transient line first.
  void line(const std::string& text);
  bool is_terminal() const { return terminal_; }

 private:
  bool quiet_, terminal_;
  double plain_interval_s_;
  bool transient_open_ = false;
  std::chrono::steady_clock::time_point last_;
};

// "1h02m", "3m05s", "12.4s": a duration for people.
std::string format_duration(double seconds);
// "48.2k", "1.35M": a rate for people.
std::string format_rate(double per_second);

}  // namespace mograd
