#pragma once
// `mograd live`'s engine: Live Link Face datagrams in, each frame judged and cleaned by its
// subject (live_subject.h), sent on in the same format, and recorded raw and cleaned
// (take_recorder.h). Bad traffic is counted and dropped; nothing a sender does stops the
// relay or another subject's stream. One thread: a frame is cleaned as it arrives, and
// between datagrams (at least every 100 ms) the relay writes its status line, reports the
// events it has counted (at most one line per kind per 10 s), flushes the recordings and
// says so when no packets arrive.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "train/live/live_stats.h"
#include "train/live/live_subject.h"
#include "train/live/take_recorder.h"
#include "train/live/udp_socket.h"

namespace mograd {

struct LiveRelayOptions {
  UdpAddress listen;
  std::optional<UdpAddress> forward;
  std::string record_dir;           // "" records nothing
  LiveTiming timing;
  std::size_t max_subjects = 16;    // more at once are dropped (after evicting silent ones)
  WeightFormat format = WeightFormat::f32;
  bool raw = false;                 // forward and record the estimate unclipped (default: [0, 1])
  double status_every = 1.0;        // seconds between status lines; 0: none
  double quiet_after = 3.0;         // seconds without a datagram before saying so
};

std::int64_t steady_ns();

class LiveRelay {
 public:
  // `model`: null relays frames unchanged. `log`: status and reports (stderr).
  LiveRelay(Cleaner* model, LiveRelayOptions options, std::FILE* log);
  ~LiveRelay();

  // Receives until `stop()` is true (checked after every datagram and every 100 ms).
  void run(const std::function<bool()>& stop);
  // One datagram received at `received_ns` (steady_ns()); `cut` when the socket had to cut
  // it short (longer than any packet).
  void handle(std::span<const std::uint8_t> datagram, bool cut, std::int64_t received_ns);
  // The periodic work between datagrams.
  void tick(std::int64_t now_ns);
  // Writes every recording's held rows (at the end and on a stop).
  void flush_recordings();

  const LiveCounters& counters() const { return counters_; }
  const LatencyHistogram& latency() const { return latency_; }
  UdpAddress listening() const { return socket_.local(); }
  std::size_t subjects() const { return subjects_.size(); }
  std::string summary() const;

 private:
  struct Slot;
  Slot* find_or_add_subject(const LiveLinkPacket& p, std::int64_t now_ns);
  void count(LiveEvent e, const char* what);
  void record(Slot& s, const LiveFrameTime& t, std::int64_t now_ns);
  void say(const std::string& line);
  void status_line(std::int64_t now_ns);

  Cleaner* model_;
  LiveRelayOptions options_;
  std::FILE* log_;
  bool log_is_tty_;
  UdpSocket socket_, out_;
  std::vector<std::size_t> slots_;
  std::vector<std::unique_ptr<Slot>> subjects_;
  std::string session_;  // the recordings' name prefix (the start time)
  LiveLinkPacket packet_;
  std::array<float, kLiveLinkValues> raw_{};
  std::vector<std::uint8_t> receive_buffer_, send_buffer_;
  sockaddr_in sender_{};
  LiveCounters counters_, reported_, at_status_;
  LatencyHistogram latency_, window_latency_;
  std::int64_t start_ns_, last_datagram_ns_, last_report_ns_, last_status_ns_, last_quiet_ns_ = 0;
  bool status_pending_newline_ = false;
};

}  // namespace mograd
