#include "train/live/live_stats.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace mograd {

namespace {
constexpr std::int64_t kFineBins = 10'000;   // 1 µs each, to 10 ms
constexpr std::int64_t kCoarseBins = 9'990;  // 1 ms each, 10 ms to 10 s
}  // namespace

const char* live_event_name(LiveEvent e) {
  switch (e) {
    case LiveEvent::truncated: return "truncated";
    case LiveEvent::oversized: return "oversized";
    case LiveEvent::wrong_version: return "wrong_version";
    case LiveEvent::malformed: return "malformed";
    case LiveEvent::nonfinite: return "nonfinite";
    case LiveEvent::duplicate: return "duplicate";
    case LiveEvent::late: return "late";
    case LiveEvent::too_many_subjects: return "too_many_subjects";
    case LiveEvent::new_take: return "new_take";
    case LiveEvent::after_gap: return "after_gap";
    case LiveEvent::nonfinite_output: return "nonfinite_output";
    case LiveEvent::send_failed: return "send_failed";
    case LiveEvent::count_: break;
  }
  return "?";
}

bool is_drop(LiveEvent e) { return e <= LiveEvent::too_many_subjects || e == LiveEvent::send_failed; }

LatencyHistogram::LatencyHistogram() : bins_(kFineBins + kCoarseBins + 1, 0) {}

void LatencyHistogram::add(std::int64_t ns) {
  ns = std::max<std::int64_t>(ns, 0);
  const std::int64_t us = ns / 1000;
  const std::int64_t bin = us < kFineBins ? us : std::min(kFineBins + (us - kFineBins) / 1000, kFineBins + kCoarseBins);
  ++bins_[static_cast<std::size_t>(bin)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

void LatencyHistogram::clear() {
  std::fill(bins_.begin(), bins_.end(), 0);
  count_ = max_ns_ = 0;
}

double LatencyHistogram::percentile(double p) const {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::int64_t>(std::ceil(p * static_cast<double>(count_)));
  std::int64_t seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= std::max<std::int64_t>(rank, 1)) {
      const auto bin = static_cast<std::int64_t>(b);
      if (bin < kFineBins) return static_cast<double>(bin + 1);
      if (bin < kFineBins + kCoarseBins) return static_cast<double>(kFineBins + (bin - kFineBins + 1) * 1000);
      return max_us();
    }
  }
  return max_us();
}

std::int64_t LiveCounters::dropped() const {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < kLiveEvents; ++i)
    if (is_drop(static_cast<LiveEvent>(i))) n += events[i];
  return n;
}

std::string describe_events(const LiveCounters& now, const LiveCounters& before) {
  std::string out;
  for (std::size_t i = 0; i < kLiveEvents; ++i) {
    const std::int64_t n = now.events[i] - before.events[i];
    if (n == 0) continue;
    if (!out.empty()) out += ", ";
    out += fmt::format("{} {}", n, live_event_name(static_cast<LiveEvent>(i)));
  }
  return out;
}

std::string live_summary(const LiveCounters& c, const LatencyHistogram& latency, double seconds) {
  std::string out = fmt::format("live: {:.1f} s, {} datagrams in, {} frames out, {} dropped\n", seconds, c.datagrams,
                                c.frames_out, c.dropped());
  for (std::size_t i = 0; i < kLiveEvents; ++i) {
    const auto e = static_cast<LiveEvent>(i);
    out += fmt::format("live:   {:<18} {}{}\n", live_event_name(e), c.events[i], is_drop(e) ? " (dropped)" : "");
  }
  out += fmt::format("live: latency receive to send: p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us ({} frames)\n",
                     latency.percentile(0.5), latency.percentile(0.99), latency.max_us(), latency.count());
  return out;
}

}  // namespace mograd
