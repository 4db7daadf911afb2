// No allocation per frame: every operator new of this test binary is counted, and a frame
// through the relay (decode, subject lookup, clean, encode, send on 127.0.0.1, record both
// streams, the latency histograms) after the first frames of a take allocates nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "tests/live/live_test_support.h"
#include "train/live/live_relay.h"

namespace {
std::atomic<long> g_news{0};
}

void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace mograd {
namespace {

TEST(LiveAllocations, AFrameThroughTheRelayAllocatesNothing) {
  auto model = live_test::small_cleaner();
  UdpSocket sink;
  sink.bind(parse_udp_address("127.0.0.1:0", "test", false));
  const std::string dir = (std::filesystem::temp_directory_path() / ("mograd_live_alloc" + std::to_string(::getpid()))).string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  LiveRelayOptions o;
  o.listen = parse_udp_address("127.0.0.1:0", "test", false);
  o.forward = sink.local();
  o.record_dir = dir;
  o.status_every = 0;
  LiveRelay relay(model.get(), o, nullptr);
  // Two subjects, packets made in advance (making them allocates).
  std::vector<std::vector<std::uint8_t>> packets;
  for (int f = 0; f < 600; ++f)
    for (const char* s : {"a", "b"}) {
      packets.emplace_back();
      encode_live_link(live_test::frame(f, s, std::string("device-") + s), packets.back());
    }
  std::vector<std::uint8_t> drained(kLiveLinkMaxBytes + 1);
  const std::size_t warm = 100;  // the first frames: subjects, recorders, buffers grow
  long before = 0;
  for (std::size_t i = 0; i < packets.size(); ++i) {
    if (i == warm) before = g_news.load();
    const std::int64_t now = steady_ns();
    relay.handle(packets[i], false, now);
    relay.tick(now);
    while (sink.receive(drained, 0) >= 0) {
    }
  }
  const long during = g_news.load() - before;
  EXPECT_EQ(relay.counters().frames_out, 1200);
  EXPECT_EQ(during, 0) << "allocations in " << packets.size() - warm << " frames";
  relay.flush_recordings();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mograd
