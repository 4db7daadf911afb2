#include "train/live/latency_selftest.h"

#include <time.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "train/live/live_relay.h"

namespace mograd {

namespace {

std::int64_t thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
}

UdpAddress loopback(int port) { return parse_udp_address(fmt::format("127.0.0.1:{}", port), "selftest", false); }

}  // namespace

LatencySelftestResult run_latency_selftest(Cleaner& model, const LatencySelftestOptions& o) {
  UdpSocket sink;
  sink.bind(loopback(0));
  LiveRelayOptions ro;
  ro.listen = loopback(0);
  ro.forward = sink.local();
  ro.format = o.format;
  ro.status_every = 0;
  ro.quiet_after = 1e9;
  LiveRelay relay(&model, ro, nullptr);
  const UdpAddress relay_at = relay.listening();
  const auto frames = static_cast<std::int64_t>(std::llround(o.seconds * o.fps));
  // Each frame's send time, by frame number, for the end-to-end figure.
  std::vector<std::atomic<std::int64_t>> sent_at(static_cast<std::size_t>(frames));
  LatencyHistogram e2e;
  std::atomic<bool> sender_done{false};
  std::atomic<std::int64_t> received{0};

  std::thread sender([&] {
    UdpSocket out;
    LiveLinkPacket p;
    p.subject = "selftest";
    p.device_id = "mograd-selftest";
    p.rate_numerator = static_cast<std::int32_t>(std::llround(o.fps));
    std::vector<std::uint8_t> bytes;
    const std::int64_t start = steady_ns();
    for (std::int64_t f = 0; f < frames; ++f) {
      const std::int64_t due = start + static_cast<std::int64_t>(static_cast<double>(f) / o.fps * 1e9);
      while (steady_ns() < due) std::this_thread::sleep_for(std::chrono::microseconds(200));
      p.frame_number = static_cast<std::int32_t>(f);
      for (std::size_t i = 0; i < kLiveLinkValues; ++i)
        p.values[i] = 0.5f + 0.4f * static_cast<float>(std::sin(0.05 * static_cast<double>(f) + static_cast<double>(i)));
      encode_live_link(p, bytes);
      sent_at[static_cast<std::size_t>(f)] = steady_ns();
      out.send(bytes, relay_at);
    }
    sender_done = true;
  });
  std::thread receiver([&] {
    std::vector<std::uint8_t> buf(kLiveLinkMaxBytes + 1);
    LiveLinkPacket p;
    std::int64_t idle_since = 0;
    while (true) {
      const std::int64_t n = sink.receive(buf, 50);
      const std::int64_t now = steady_ns();
      if (n < 0) {
        if (!sender_done) continue;
        if (idle_since == 0) idle_since = now;
        if (now - idle_since > 300'000'000) break;
        continue;
      }
      idle_since = 0;
      if (decode_live_link(std::span(buf.data(), static_cast<std::size_t>(n)), p).problem != PacketProblem::none)
        continue;
      if (p.frame_number >= 0 && p.frame_number < frames)
        e2e.add(now - sent_at[static_cast<std::size_t>(p.frame_number)].load());
      ++received;
    }
  });
  const std::int64_t cpu0 = thread_cpu_ns(), wall0 = steady_ns();
  std::int64_t idle_since = 0;
  relay.run([&] {
    if (!sender_done) return false;
    if (relay.counters().datagrams >= frames) return true;
    if (idle_since == 0) idle_since = steady_ns();
    return steady_ns() - idle_since > 300'000'000;
  });
  const std::int64_t cpu1 = thread_cpu_ns(), wall1 = steady_ns();
  sender.join();
  receiver.join();
  LatencySelftestResult r;
  r.frames_sent = frames;
  r.frames_forwarded = relay.counters().frames_out;
  r.frames_received = received;
  r.p50_us = relay.latency().percentile(0.5);
  r.p99_us = relay.latency().percentile(0.99);
  r.max_us = relay.latency().max_us();
  r.e2e_p50_us = e2e.percentile(0.5);
  r.e2e_p99_us = e2e.percentile(0.99);
  r.cpu_share = static_cast<double>(cpu1 - cpu0) / static_cast<double>(wall1 - wall0);
  return r;
}

std::string LatencySelftestResult::describe(const Cleaner& model, const LatencySelftestOptions& o) const {
  const CleanerConfig& c = model.config();
  return fmt::format(
      "selftest: {} frames at {:g} fps over 127.0.0.1 ({:g} s), cleaner {} channels, {} layers x {} units{}\n"
      "selftest: forwarded {}, received by the sink {}\n"
      "selftest: relay latency receive to send: p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us\n"
      "selftest: end to end (sender to sink, through the relay): p50 {:.0f} us, p99 {:.0f} us\n"
      "selftest: relay CPU {:.1f}% of one core\n",
      frames_sent, o.fps, o.seconds, c.num_channels(), c.layers, c.hidden,
      o.format == WeightFormat::bf16 ? ", bf16 weights" : "", frames_forwarded, frames_received, p50_us, p99_us,
      max_us, e2e_p50_us, e2e_p99_us, 100.0 * cpu_share);
}

}  // namespace mograd
