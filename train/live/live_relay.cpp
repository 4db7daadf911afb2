#include "train/live/live_relay.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <ctime>
#include <filesystem>

#include <fmt/format.h>

#include "tensor/error.h"

namespace mograd {

namespace {
constexpr std::int64_t kSecond = 1'000'000'000;
constexpr std::int64_t kReportEvery = 10 * kSecond;  // counted events: one line per 10 s
constexpr std::int64_t kEvictAfter = 10 * kSecond;   // a subject silent this long gives up its slot
constexpr int kPollMs = 100;

// A subject name as a file name: letters, digits, '-', '_' and '.' kept, others '_'.
std::string file_safe(const std::string& name) {
  std::string out;
  for (char c : name.substr(0, 64))
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  if (out.empty() || out[0] == '.') out.insert(0, "subject");
  return out;
}

std::string session_stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &local);
  return buf;
}

LiveEvent event_of(PacketProblem p) {
  switch (p) {
    case PacketProblem::truncated: return LiveEvent::truncated;
    case PacketProblem::oversized: return LiveEvent::oversized;
    case PacketProblem::wrong_version: return LiveEvent::wrong_version;
    case PacketProblem::nonfinite: return LiveEvent::nonfinite;
    default: return LiveEvent::malformed;
  }
}

}  // namespace

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct LiveRelay::Slot {
  LiveSubject subject;
  std::unique_ptr<TakeRecorder> raw, clean;
  std::int64_t recorded_take = 0, take_started_ns = 0;
  bool recording_stopped = false;
};

LiveRelay::LiveRelay(Cleaner* model, LiveRelayOptions options, std::FILE* log)
    : model_(model),
      options_(std::move(options)),
      log_(log),
      log_is_tty_(log && ::isatty(::fileno(log))),
      session_(session_stamp()),
      receive_buffer_(kLiveLinkMaxBytes + 1) {
  if (model_) slots_ = model_slots(*model_);
  if (!options_.record_dir.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(options_.record_dir, ec))
      fail("[live] --record {}: not a directory (create it first)", options_.record_dir);
  }
  socket_.bind(options_.listen);
  start_ns_ = last_datagram_ns_ = last_report_ns_ = last_status_ns_ = steady_ns();
  send_buffer_.reserve(kLiveLinkMaxBytes);
  packet_.device_id.reserve(kLiveLinkMaxName);
  packet_.subject.reserve(kLiveLinkMaxName);
}

LiveRelay::~LiveRelay() = default;

void LiveRelay::say(const std::string& line) {
  if (!log_) return;
  if (status_pending_newline_) std::fputs("\r\x1b[K", log_);
  status_pending_newline_ = false;
  std::fputs(line.c_str(), log_);
  std::fputc('\n', log_);
  std::fflush(log_);
}

void LiveRelay::count(LiveEvent e, const char* what) {
  // The first of each kind is said at once (with what was wrong), later ones every 10 s.
  if (counters_[e]++ == 0)
    say(fmt::format("live: {} from {}: {} ({}more are counted and reported every 10 s)", live_event_name(e),
                    address_text(sender_), what, is_drop(e) ? "dropped; " : ""));
}

LiveRelay::Slot* LiveRelay::find_or_add_subject(const LiveLinkPacket& p, std::int64_t now_ns) {
  for (auto& s : subjects_)
    if (s->subject.is(p)) return s.get();
  if (subjects_.size() >= options_.max_subjects) {
    auto oldest = std::min_element(subjects_.begin(), subjects_.end(),
                                   [](auto& a, auto& b) { return a->subject.last_seen_ns < b->subject.last_seen_ns; });
    if (now_ns - (*oldest)->subject.last_seen_ns < kEvictAfter) return nullptr;
    say(fmt::format("live: subject {} silent for 10 s, its slot given to {}", (*oldest)->subject.subject(), p.subject));
    subjects_.erase(oldest);
  }
  subjects_.push_back(std::make_unique<Slot>(
      Slot{LiveSubject(p.device_id, p.subject, model_, slots_, options_.format, options_.timing, options_.raw), nullptr, nullptr, 0}));
  say(fmt::format("live: new subject {} (device {}) from {}", p.subject, p.device_id, address_text(sender_)));
  return subjects_.back().get();
}

void LiveRelay::record(Slot& s, const LiveFrameTime& t, std::int64_t now_ns) {
  if (options_.record_dir.empty() || s.recording_stopped) return;
  try {
    // A new take (time went back) starts new files: a CSV's times must increase. A sender
    // whose time jumps back again within a second would make a file pair per packet.
    if (s.recorded_take != s.subject.takes()) {
      s.raw.reset();
      s.clean.reset();
      if (s.recorded_take > 0 && now_ns - s.take_started_ns < kSecond)
        fail("[live] {}: its frame times jump back more than once a second (a new take each time)",
             s.subject.subject());
      s.recorded_take = s.subject.takes();
      s.take_started_ns = now_ns;
      // Two devices sending the same subject name get their device ids in their files' names.
      const bool shared_name = std::count_if(subjects_.begin(), subjects_.end(), [&](const auto& o) {
                                 return o->subject.subject() == s.subject.subject();
                               }) > 1;
      const std::string stem = fmt::format("{}/{}_{}{}{}_take{}", options_.record_dir, session_,
                                           file_safe(s.subject.subject()), shared_name ? "_" : "",
                                           shared_name ? file_safe(s.subject.device_id()) : "", s.recorded_take);
      s.raw = std::make_unique<TakeRecorder>(stem + "_raw.csv");
      if (model_) s.clean = std::make_unique<TakeRecorder>(stem + "_clean.csv");
      say(fmt::format("live: recording {} to {}_raw.csv{}", s.subject.subject(), stem, model_ ? " and _clean.csv" : ""));
    }
    if (s.raw) s.raw->append(t, raw_);
    if (s.clean) s.clean->append(t, packet_.values);
  } catch (const Error& e) {
    // A full disk must not stop the character: the frames still go on.
    say(fmt::format("live: recording stopped for {}: {}", s.subject.subject(), e.what()));
    s.raw.reset();
    s.clean.reset();
    s.recording_stopped = true;
  }
}

void LiveRelay::handle(std::span<const std::uint8_t> datagram, bool cut, std::int64_t received_ns) {
  ++counters_.datagrams;
  last_datagram_ns_ = received_ns;
  if (cut) return count(LiveEvent::oversized, "longer than the largest packet");
  if (const PacketCheck c = decode_live_link(datagram, packet_); c.problem != PacketProblem::none)
    return count(event_of(c.problem), c.what);
  Slot* s = find_or_add_subject(packet_, received_ns);
  if (!s) return count(LiveEvent::too_many_subjects, "a subject beyond --max-subjects");
  s->subject.last_seen_ns = received_ns;
  const LiveFrameTime t = live_frame_time(packet_);
  raw_ = packet_.values;
  const FrameVerdict v = s->subject.accept(packet_, t);
  switch (v) {
    case FrameVerdict::duplicate: return count(LiveEvent::duplicate, "a frame time already seen");
    case FrameVerdict::late: return count(LiveEvent::late, "a frame time before the previous frame's");
    case FrameVerdict::new_take: counters_[LiveEvent::new_take]++; break;
    case FrameVerdict::after_gap: counters_[LiveEvent::after_gap]++; break;
    case FrameVerdict::nonfinite_output:
      count(LiveEvent::nonfinite_output, "values so large that the cleaned frame overflowed (state reset, frame sent as captured)");
      break;
    case FrameVerdict::cleaned: break;
  }
  if (options_.forward) {
    encode_live_link(packet_, send_buffer_);
    if (out_.send(send_buffer_, *options_.forward))
      ++counters_.frames_out;
    else
      count(LiveEvent::send_failed, "the system refused to send");
  }
  const std::int64_t sent_ns = steady_ns();
  latency_.add(sent_ns - received_ns);
  window_latency_.add(sent_ns - received_ns);
  record(*s, t, received_ns);
}

void LiveRelay::status_line(std::int64_t now_ns) {
  const double dt = static_cast<double>(now_ns - last_status_ns_) / kSecond;
  const std::string line = fmt::format(
      "live: {:5.1f} frames/s in, {:5.1f} out | latency p50 {:.0f} us p99 {:.0f} us | dropped {} | subjects {}",
      static_cast<double>(counters_.datagrams - at_status_.datagrams) / dt,
      static_cast<double>(counters_.frames_out - at_status_.frames_out) / dt, window_latency_.percentile(0.5),
      window_latency_.percentile(0.99), counters_.dropped(), subjects_.size());
  if (log_is_tty_) {
    std::fprintf(log_, "\r%s\x1b[K", line.c_str());
    std::fflush(log_);
    status_pending_newline_ = true;
  } else {
    say(line);
  }
  at_status_ = counters_;
  window_latency_.clear();
  last_status_ns_ = now_ns;
}

void LiveRelay::tick(std::int64_t now_ns) {
  if (now_ns - last_report_ns_ >= kReportEvery) {
    const std::string what = describe_events(counters_, reported_);
    if (!what.empty()) say(fmt::format("live: in the last {:.0f} s: {}", double(now_ns - last_report_ns_) / kSecond, what));
    reported_ = counters_;
    last_report_ns_ = now_ns;
  }
  const auto quiet = static_cast<std::int64_t>(options_.quiet_after * kSecond);
  if (now_ns - last_datagram_ns_ >= quiet && now_ns - last_quiet_ns_ >= kReportEvery) {
    say(fmt::format("live: no packets on {} for {:.0f} s: in Live Link Face, Settings > Live Link > add this "
                    "machine's address and port {} as a target, and check the firewall lets UDP in",
                    listening().text, double(now_ns - last_datagram_ns_) / kSecond, ntohs(listening().addr.sin_port)));
    last_quiet_ns_ = now_ns;
  }
  if (options_.status_every > 0 && now_ns - last_status_ns_ >= static_cast<std::int64_t>(options_.status_every * kSecond))
    status_line(now_ns);
  for (auto& s : subjects_)
    for (TakeRecorder* r : {s->raw.get(), s->clean.get()}) {
      if (!r) continue;
      try {
        r->flush(now_ns);
      } catch (const Error& e) {
        say(fmt::format("live: recording stopped for {}: {}", s->subject.subject(), e.what()));
        s->raw.reset();
        s->clean.reset();
        s->recording_stopped = true;
        break;
      }
    }
}

void LiveRelay::flush_recordings() {
  for (auto& s : subjects_)
    for (TakeRecorder* r : {s->raw.get(), s->clean.get()})
      if (r) try {
          r->flush(steady_ns(), true);
        } catch (const Error& e) {
          say(fmt::format("live: {}", e.what()));
        }
}

void LiveRelay::run(const std::function<bool()>& stop) {
  say(fmt::format("live: listening on {}{}{}", listening().text,
                  options_.forward ? ", forwarding to " + options_.forward->text : "",
                  options_.record_dir.empty() ? "" : ", recording to " + options_.record_dir));
  while (!stop()) {
    bool cut = false;
    const std::int64_t n = socket_.receive(receive_buffer_, kPollMs, &cut, &sender_);
    const std::int64_t now = steady_ns();
    if (n >= 0) handle(std::span(receive_buffer_.data(), static_cast<std::size_t>(n)), cut, now);
    tick(now);
  }
  flush_recordings();
  if (status_pending_newline_ && log_) std::fputc('\n', log_);
  status_pending_newline_ = false;
}

std::string LiveRelay::summary() const {
  return live_summary(counters_, latency_, static_cast<double>(steady_ns() - start_ns_) / kSecond);
}

}  // namespace mograd
