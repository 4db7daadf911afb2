#pragma once
// `mograd live --selftest-latency`: the relay measured on this machine's loopback. A
// sender thread streams synthetic frames at a fixed rate to a relay on 127.0.0.1, which
// cleans and forwards them to a sink thread; the relay's own receive-to-send latency, the
// CPU time of its thread as a share of one core, and the end-to-end time (sender to sink)
// are reported. docs/live.md quotes its figures.
#include <cstdint>
#include <string>

#include "train/models/cleaner.h"

namespace mograd {

struct LatencySelftestOptions {
  double seconds = 10;
  double fps = 60;
  WeightFormat format = WeightFormat::f32;
};

struct LatencySelftestResult {
  std::int64_t frames_sent = 0, frames_forwarded = 0, frames_received = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;      // relay: receive to send
  double e2e_p50_us = 0, e2e_p99_us = 0;          // sender's send to sink's receive
  double cpu_share = 0;                           // relay thread CPU / wall time
  std::string describe(const Cleaner& model, const LatencySelftestOptions& o) const;
};

LatencySelftestResult run_latency_selftest(Cleaner& model, const LatencySelftestOptions& options);

}  // namespace mograd
