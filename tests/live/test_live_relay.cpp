// The relay (train/live/live_relay.h) on 127.0.0.1: good frames of one subject keep
// flowing while another sender's traffic is bad in every way (each drop counted by its
// reason); frames go on in the packet format with the model's channels cleaned; the
// recordings are Live Link Face CSV that mograd import reads while the session still runs;
// a full subject table drops newcomers; the latency histogram's percentiles.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <thread>

#include "tests/live/live_test_support.h"
#include "train/data/csv.h"
#include "train/live/live_relay.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

UdpAddress loopback(int port = 0) { return parse_udp_address("127.0.0.1:" + std::to_string(port), "test", false); }

std::vector<std::uint8_t> bytes_of(const LiveLinkPacket& p) {
  std::vector<std::uint8_t> b;
  encode_live_link(p, b);
  return b;
}

// What the sink has received (waits up to 2 s for `n` datagrams).
std::vector<LiveLinkPacket> drain(UdpSocket& sink, std::size_t n) {
  std::vector<LiveLinkPacket> got;
  std::vector<std::uint8_t> buf(kLiveLinkMaxBytes + 1);
  const std::int64_t until = steady_ns() + 2'000'000'000;
  while (got.size() < n && steady_ns() < until) {
    const std::int64_t len = sink.receive(buf, 50);
    if (len < 0) continue;
    LiveLinkPacket p;
    EXPECT_EQ(decode_live_link(std::span(buf.data(), static_cast<std::size_t>(len)), p).problem, PacketProblem::none);
    got.push_back(p);
  }
  return got;
}

struct Fixture {
  std::shared_ptr<Cleaner> model = live_test::small_cleaner();
  UdpSocket sink;
  std::string dir;
  std::unique_ptr<LiveRelay> relay;
  explicit Fixture(const std::string& name, std::size_t max_subjects = 16) {
    sink.bind(loopback());
    dir = (fs::temp_directory_path() / ("mograd_live_" + name + std::to_string(::getpid()))).string();
    fs::remove_all(dir);
    fs::create_directories(dir);
    LiveRelayOptions o;
    o.listen = loopback();
    o.forward = sink.local();
    o.record_dir = dir;
    o.status_every = 0;
    o.max_subjects = max_subjects;
    relay = std::make_unique<LiveRelay>(model.get(), o, nullptr);
  }
  ~Fixture() { fs::remove_all(dir); }
  void send(const std::vector<std::uint8_t>& b) { relay->handle(b, false, steady_ns()); }
  std::vector<fs::path> recordings(const std::string& suffix) const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().string().ends_with(suffix)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  }
};

TEST(LiveRelay, BadTrafficIsCountedByReasonWhileAGoodStreamFlows) {
  Fixture fx("bad");
  std::vector<std::uint8_t> nan_frame = bytes_of([] {
    LiveLinkPacket p = live_test::frame(3, "bad");
    p.values[0] = std::nanf("");
    return p;
  }());
  std::vector<std::uint8_t> wrong_version = bytes_of(live_test::frame(0, "bad"));
  wrong_version[0] = 7;
  const std::vector<std::uint8_t> good0 = bytes_of(live_test::frame(0, "bad"));
  for (int f = 0; f < 30; ++f) {
    fx.send(bytes_of(live_test::frame(f, "good")));
    switch (f % 6) {
      case 0: fx.send({good0.begin(), good0.begin() + 50}); break;  // truncated
      case 1: fx.send(wrong_version); break;
      case 2: fx.send(nan_frame); break;
      case 3: fx.send({6, 0, 0, 0, 10, 'a', 'b'}); break;          // truncated inside a name
      case 4: fx.send(good0); break;                                 // duplicate after the first
      case 5: fx.relay->handle(std::vector<std::uint8_t>(900, 6), true, steady_ns()); break;  // cut by the socket
    }
  }
  const LiveCounters& c = fx.relay->counters();
  EXPECT_EQ(c.datagrams, 60);
  EXPECT_EQ(c[LiveEvent::truncated], 10);
  EXPECT_EQ(c[LiveEvent::wrong_version], 5);
  EXPECT_EQ(c[LiveEvent::nonfinite], 5);
  EXPECT_EQ(c[LiveEvent::oversized], 5);
  EXPECT_EQ(c[LiveEvent::duplicate], 4);  // the first frame 0 of "bad" was a new take
  EXPECT_EQ(c[LiveEvent::new_take], 2);
  EXPECT_EQ(c.frames_out, 31);
  const std::vector<LiveLinkPacket> got = drain(fx.sink, 31);
  ASSERT_EQ(got.size(), 31u);
  int good = 0;
  for (const LiveLinkPacket& p : got)
    if (p.subject == "good") {
      EXPECT_EQ(p.frame_number, live_test::frame(good++, "good").frame_number);
    }
  EXPECT_EQ(good, 30);
}

TEST(LiveRelay, ForwardsCleanedFramesAndRecordsBothStreamsAsReadableCsv) {
  Fixture fx("rec");
  const std::vector<std::size_t> slots = model_slots(*fx.model);
  for (int f = 0; f < 40; ++f) fx.send(bytes_of(live_test::frame(f)));
  const std::vector<LiveLinkPacket> got = drain(fx.sink, 40);
  ASSERT_EQ(got.size(), 40u);
  EXPECT_NE(got[20].values[slots[0]], live_test::frame(20).values[slots[0]]);
  EXPECT_EQ(got[20].values[52], live_test::frame(20).values[52]);  // HeadYaw passes through
  // Mid-session (the files still open): after the once-a-second flush, whole rows.
  fx.relay->flush_recordings();
  const auto raw = fx.recordings("_raw.csv"), clean = fx.recordings("_clean.csv");
  ASSERT_EQ(raw.size(), 1u);
  ASSERT_EQ(clean.size(), 1u);
  const std::vector<std::string> channels(live_link_packet_names().begin(), live_link_packet_names().end());
  const CsvImportResult r = import_csv(raw[0].string(), channels), c = import_csv(clean[0].string(), channels);
  ASSERT_EQ(r.sequence.frames(), 40);
  ASSERT_EQ(c.sequence.frames(), 40);
  EXPECT_EQ(r.start_timecode, "10:00:00:00.000");
  EXPECT_EQ(r.sequence.fps, 60);
  const float* rv = r.sequence.clean.data<float>();
  const float* cv = c.sequence.clean.data<float>();
  for (std::int64_t f = 0; f < 40; ++f)
    for (std::size_t i = 0; i < kLiveLinkValues; ++i) {
      EXPECT_EQ(rv[f * 61 + static_cast<std::int64_t>(i)], live_test::frame(static_cast<int>(f)).values[i]);
      EXPECT_EQ(cv[f * 61 + static_cast<std::int64_t>(i)], got[static_cast<std::size_t>(f)].values[i]);
    }
}

// Values near float's limit are no capture: dropped before they reach the cleaner, and
// neither the frames sent on nor the recordings hold anything but finite values.
TEST(LiveRelay, HugeValuesAreDroppedAndTheRecordingStaysReadable) {
  Fixture fx("huge");
  for (int f = 0; f < 30; ++f) {
    LiveLinkPacket p = live_test::frame(f);
    if (f == 10 || f == 11)
      for (std::size_t i = 0; i < kLiveLinkValues; ++i) p.values[i] = (i + f) % 2 ? 3e38f : -3e38f;
    fx.send(bytes_of(p));
  }
  EXPECT_EQ(fx.relay->counters()[LiveEvent::malformed], 2);
  const std::vector<LiveLinkPacket> got = drain(fx.sink, 28);
  ASSERT_EQ(got.size(), 28u);
  for (const LiveLinkPacket& p : got)
    for (float v : p.values) ASSERT_TRUE(std::isfinite(v) && v >= 0 && v <= 1) << p.frame_number;
  fx.relay->flush_recordings();
  const std::vector<std::string> channels(live_link_packet_names().begin(), live_link_packet_names().end());
  for (const char* suffix : {"_raw.csv", "_clean.csv"}) {
    const auto files = fx.recordings(suffix);
    ASSERT_EQ(files.size(), 1u) << suffix;
    EXPECT_EQ(import_csv(files[0].string(), channels).sequence.frames(), 28) << suffix;
  }
}

TEST(LiveRelay, ARestartedSenderStartsANewRecording) {
  Fixture fx("restart");
  const std::int64_t t0 = steady_ns();
  // 100 frames (1.67 s as received), then the sender starts again at frame 0.
  for (int f = 0; f < 110; ++f) fx.relay->handle(bytes_of(live_test::frame(f % 100)), false, t0 + f * 16'666'667);
  fx.relay->flush_recordings();
  EXPECT_EQ(fx.recordings("_raw.csv").size(), 2u);
  EXPECT_EQ(fx.relay->counters()[LiveEvent::new_take], 2);
}

TEST(LiveRelay, TimeJumpingBackAndForthStopsTheRecordingNotTheFrames) {
  Fixture fx("jumps");
  for (int f = 0; f < 50; ++f) fx.send(bytes_of(live_test::frame(f % 2 == 0 ? 1000 + f : f)));
  fx.relay->flush_recordings();
  EXPECT_EQ(fx.recordings("_raw.csv").size(), 1u);  // not one file per jump
  EXPECT_EQ(fx.relay->counters()[LiveEvent::new_take], 26);  // every step back; the steps forward are gaps
  EXPECT_EQ(fx.relay->counters()[LiveEvent::after_gap], 24);
  EXPECT_EQ(fx.relay->counters().frames_out, 50);
}

TEST(LiveRelay, TwoDevicesWithOneSubjectNameRecordApart) {
  Fixture fx("names");
  for (int f = 0; f < 5; ++f)
    for (const char* d : {"phone-a", "phone-b"}) fx.send(bytes_of(live_test::frame(f, "face", d)));
  fx.relay->flush_recordings();
  const auto raw = fx.recordings("_raw.csv");
  ASSERT_EQ(raw.size(), 2u);
  // The first device's files were made before the name was shared.
  EXPECT_NE(raw[0].string().find("_face_phone-b_take1_raw"), std::string::npos) << raw[0];
  EXPECT_NE(raw[1].string().find("_face_take1_raw"), std::string::npos) << raw[1];
  EXPECT_EQ(fx.relay->counters().frames_out, 10);
}

TEST(LiveRelay, AFullSubjectTableDropsNewcomersNotTheSubjectsItHas) {
  Fixture fx("full", 2);
  for (int f = 0; f < 5; ++f)
    for (const char* s : {"a", "b", "c"}) fx.send(bytes_of(live_test::frame(f, s)));
  EXPECT_EQ(fx.relay->counters()[LiveEvent::too_many_subjects], 5);
  EXPECT_EQ(fx.relay->counters().frames_out, 10);
  EXPECT_EQ(fx.relay->subjects(), 2u);
}

TEST(LiveRelay, ReceivesOverTheSocketAndStops) {
  Fixture fx("socket");
  UdpSocket phone;
  const UdpAddress at = fx.relay->listening();
  std::thread sender([&] {
    for (int f = 0; f < 20; ++f) {
      phone.send(bytes_of(live_test::frame(f)), at);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const std::int64_t until = steady_ns() + 5'000'000'000;
  fx.relay->run([&] { return fx.relay->counters().datagrams >= 20 || steady_ns() > until; });
  sender.join();
  EXPECT_EQ(fx.relay->counters().frames_out, 20);
  EXPECT_EQ(drain(fx.sink, 20).size(), 20u);
  EXPECT_NE(fx.relay->summary().find("20 frames out"), std::string::npos) << fx.relay->summary();
}

TEST(LatencyHistogram, PercentilesAreTheBinsUpperEdges) {
  LatencyHistogram h;
  EXPECT_EQ(h.percentile(0.5), 0);
  for (int us = 1; us <= 100; ++us) h.add(us * 1000 + 500);
  EXPECT_EQ(h.percentile(0.5), 51);
  EXPECT_EQ(h.percentile(0.99), 100);
  h.add(25'000'000);  // 25 ms: a 1 ms bin
  EXPECT_EQ(h.percentile(1.0), 26'000);
  h.add(60'000'000'000);  // past 10 s: the maximum
  EXPECT_EQ(h.percentile(1.0), 60'000'000);
}

}  // namespace
}  // namespace mograd
