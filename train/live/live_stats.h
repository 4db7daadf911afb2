#pragma once
// What a live session counts: frames in and out, every drop and reset by reason, and the
// receive-to-send latency as a histogram (fixed storage: recording a frame allocates
// nothing). The status line and the summary are made from these.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mograd {

enum class LiveEvent {
  // drops: the datagram or frame is not passed on
  truncated, oversized, wrong_version, malformed, nonfinite, duplicate, late, too_many_subjects,
  // frames passed on after a reset of their subject's state
  new_take, after_gap, nonfinite_output,
  // the forward socket refused a frame
  send_failed,
  count_
};
inline constexpr std::size_t kLiveEvents = static_cast<std::size_t>(LiveEvent::count_);
const char* live_event_name(LiveEvent e);  // "truncated", ...
bool is_drop(LiveEvent e);

// Latencies in microseconds: 1 µs bins below 10 ms, 1 ms bins to 10 s, then one bin.
class LatencyHistogram {
 public:
  LatencyHistogram();
  void add(std::int64_t nanoseconds);
  void clear();
  std::int64_t count() const { return count_; }
  // The upper edge of the bin holding the p-th fraction (0 < p <= 1) of the samples, in
  // microseconds; 0 when empty.
  double percentile(double p) const;
  double max_us() const { return static_cast<double>(max_ns_) / 1000.0; }

 private:
  std::vector<std::int64_t> bins_;
  std::int64_t count_ = 0, max_ns_ = 0;
};

struct LiveCounters {
  std::int64_t datagrams = 0, frames_out = 0;
  std::array<std::int64_t, kLiveEvents> events{};
  std::int64_t& operator[](LiveEvent e) { return events[static_cast<std::size_t>(e)]; }
  std::int64_t operator[](LiveEvent e) const { return events[static_cast<std::size_t>(e)]; }
  std::int64_t dropped() const;
};

// "12 truncated, 3 late" for the non-zero events of `now` minus `before`; "" when none.
std::string describe_events(const LiveCounters& now, const LiveCounters& before);

// The end-of-session summary (several lines).
std::string live_summary(const LiveCounters& c, const LatencyHistogram& latency, double seconds);

}  // namespace mograd
