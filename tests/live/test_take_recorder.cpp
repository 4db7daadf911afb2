// A recording (train/live/take_recorder.h): rows reach the file once a second, whole, after
// a header written at once; the file is never replaced (an existing one is an error).
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/live/live_test_support.h"
#include "tensor/error.h"
#include "train/data/csv.h"
#include "train/live/take_recorder.h"

namespace mograd {
namespace {

std::string contents(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

TEST(TakeRecorder, WritesWholeRowsAtLeastOnceASecond) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("mograd_take_" + std::to_string(::getpid()) + ".csv")).string();
  std::filesystem::remove(path);
  {
    TakeRecorder r(path);
    EXPECT_EQ(lines(contents(path)), 1u);  // the header, at once
    EXPECT_EQ(contents(path).rfind("Timecode,BlendshapeCount,EyeBlinkLeft,", 0), 0u);
    const std::int64_t t0 = 5'000'000'000;
    LiveLinkPacket p = live_test::frame(0);
    r.append(live_frame_time(p), p.values);
    r.flush(t0);  // the first flush writes
    EXPECT_EQ(lines(contents(path)), 2u);
    p = live_test::frame(1);
    r.append(live_frame_time(p), p.values);
    r.flush(t0 + 500'000'000);  // half a second later: held
    EXPECT_EQ(lines(contents(path)), 2u);
    r.flush(t0 + 1'000'000'000);  // a second later: written
    const std::string text = contents(path);
    EXPECT_EQ(lines(text), 3u);
    EXPECT_EQ(text.back(), '\n');
    EXPECT_NE(text.find("\n10:00:00:01.000,61,"), std::string::npos) << text;
    p = live_test::frame(2);
    r.append(live_frame_time(p), p.values);
  }  // closing writes the rest
  EXPECT_EQ(lines(contents(path)), 4u);
  EXPECT_THROW(TakeRecorder again(path), Error);  // never overwrites a take
  std::filesystem::remove(path);
}

std::string temp_take(const std::string& name) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("mograd_take_" + name + std::to_string(::getpid()) + ".csv")).string();
  std::filesystem::remove(path);
  return path;
}

TEST(TakeRecorder, RefusesAValueThatIsNotFinite) {
  const std::string path = temp_take("nan");
  {
    TakeRecorder r(path);
    LiveLinkPacket p = live_test::frame(0);
    r.append(live_frame_time(p), p.values);
    p = live_test::frame(1);
    p.values[3] = std::nanf("");
    try {
      r.append(live_frame_time(p), p.values);
      FAIL() << "a NaN was recorded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("nan at frame 1, channel 3"), std::string::npos) << e.what();
    }
  }
  const std::string text = contents(path);
  EXPECT_EQ(lines(text), 2u) << text;  // the header and the good row
  EXPECT_EQ(text.find("nan"), std::string::npos) << text;
  std::filesystem::remove(path);
}

// A full disk, as RLIMIT_FSIZE makes one (in a child, so the limit stays there): the write
// that fills it stops inside a row, which is cut off, so the file ends with a whole row.
TEST(TakeRecorder, AWriteThatFailsPartwayLeavesOnlyWholeRows) {
  const std::string path = temp_take("full");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails with EFBIG instead
    int status = 3;
    try {
      TakeRecorder r(path);
      const rlimit limit{4096, 4096};
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(2);
      for (int f = 0; f < 100; ++f) {
        LiveLinkPacket p = live_test::frame(f);
        r.append(live_frame_time(p), p.values);
      }
      r.flush(0, true);
    } catch (const Error&) {
      status = 0;
    }
    ::_exit(status);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "2: setrlimit failed, 3: the write did not fail";
  const std::string text = contents(path);
  EXPECT_LE(text.size(), 4096u);
  EXPECT_GT(lines(text), 1u);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const std::vector<std::string> channels(live_link_packet_names().begin(), live_link_packet_names().end());
  EXPECT_EQ(import_csv(path, channels).sequence.frames(), static_cast<std::int64_t>(lines(text)) - 1);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace mograd
