#include "train/live/live_replay.h"

#include <time.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "tensor/error.h"
#include "train/data/csv.h"
#include "train/data/csv_rows.h"
#include "train/live/live_time.h"
#include "train/live/livelink_packet.h"

namespace mograd {

namespace {

struct ReplayFrame {
  double seconds;
  LiveLinkPacket packet;
};

std::vector<std::string> packet_channels() {
  const auto& names = live_link_packet_names();
  return {names.begin(), names.end()};
}

void sleep_until(std::int64_t ns) {
  timespec t{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

std::int64_t monotonic_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

std::int64_t replay_live_link_csv(const LiveReplayOptions& o) {
  if (!(o.speed > 0)) fail("[live] --speed {}: expected a positive factor", o.speed);
  const std::vector<std::string> channels = packet_channels();
  std::filebuf file;
  if (!file.open(o.csv, std::ios::in | std::ios::binary)) fail("[live] {}: cannot open the take", o.csv);
  CsvLineReader reader(&file, o.csv, CsvImportOptions{}.max_line_bytes);
  const CsvHeader header = read_csv_header(reader, channels, {});
  if (header.layout != CsvLayout::live_link_face)
    fail("[live] {}: not a Live Link Face CSV (expected a Timecode column, as the app writes)", o.csv);
  // The rate mograd import and mograd clean tell from the whole take.
  const double fps = o.fps > 0 ? o.fps : import_csv(o.csv, channels).sequence.fps;
  const int rate = static_cast<int>(std::ceil(fps - 1e-9));
  CsvClock clock(header, fps);
  LiveLinkPacket base;
  base.subject = o.subject.empty() ? std::filesystem::path(o.csv).stem().string() : o.subject;
  base.device_id = o.device_id.empty() ? "mograd-replay" : o.device_id;
  std::vector<ReplayFrame> frames;
  CsvRow row;
  std::string line;
  while (reader.next(line)) {
    if (blank_csv_line(line)) continue;
    parse_csv_row(header, line, reader.line(), &clock, row);
    ReplayFrame f{row.time.seconds, base};
    set_live_frame_time(f.packet, row.time.timecode.seconds_of_day, row.time.timecode.frame, rate);
    for (std::size_t i = 0; i < kLiveLinkValues; ++i) f.packet.values[i] = row.values[i];
    frames.push_back(std::move(f));
  }
  if (frames.empty()) fail("[live] {}: no frames to send (a header and no rows)", o.csv);
  UdpSocket socket;
  std::vector<std::uint8_t> bytes;
  const std::int64_t start = monotonic_ns();
  for (const ReplayFrame& f : frames) {
    sleep_until(start + static_cast<std::int64_t>((f.seconds - frames.front().seconds) / o.speed * 1e9));
    encode_live_link(f.packet, bytes);
    if (!socket.send(bytes, o.to)) fail("[live] {}: cannot send to {}", o.csv, o.to.text);
  }
  return static_cast<std::int64_t>(frames.size());
}

}  // namespace mograd
