// A recording (train/live/take_recorder.h): rows reach the file once a second, whole, after
// a header written at once; the file is never replaced (an existing one is an error).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/live/live_test_support.h"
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

}  // namespace
}  // namespace mograd
