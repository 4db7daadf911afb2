// A packet's frame time (train/live/live_time.h) and one subject's judgement of its frames
// (train/live/live_subject.h): the time equals what CsvClock reads from the CSV row the app
// would write for the frame; duplicates and late frames are dropped; a restarted sender
// or a gap resets the cleaner; subjects keep separate state; unknown channels pass through.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "tests/live/live_test_support.h"
#include "train/data/csv.h"
#include "train/data/csv_rows.h"
#include "train/live/live_subject.h"
#include "train/live/live_time.h"
#include "train/models/cleaner_stream.h"

namespace mograd {
namespace {

TEST(LiveTime, IsTheTimeCsvClockReadsFromTheAppsTimecode) {
  // Rows of a CSV, through the replayer's conversion to a packet and back.
  const std::string csv = "Timecode,BlendshapeCount,JawOpen\n"
                          "11:25:20:22.440,1,0\n11:25:20:59.999,1,0\n11:25:21:00.001,1,0\n23:59:59:59.500,1,0\n";
  std::stringbuf buf(csv);
  CsvLineReader reader(&buf, "t.csv", 4096);
  const CsvHeader h = read_csv_header(reader, {"JawOpen"}, {});
  CsvClock clock(h, 60);
  CsvRow row;
  std::string line;
  std::string timecodes;
  while (reader.next(line)) {
    parse_csv_row(h, line, reader.line(), &clock, row);
    LiveLinkPacket p;
    set_live_frame_time(p, row.time.timecode.seconds_of_day, row.time.timecode.frame, 60);
    const LiveFrameTime t = live_frame_time(p);
    EXPECT_EQ(t.seconds(), row.time.seconds) << line;
    append_timecode(timecodes, t);
    timecodes += ' ';
  }
  EXPECT_EQ(timecodes, "11:25:20:22.440 11:25:20:59.999 11:25:21:00.001 23:59:59:59.500 ");
}

TEST(LiveTime, ASubframeRoundingUpCarriesIntoTheNextSecond) {
  LiveLinkPacket p;
  p.frame_number = 59;
  p.subframe = 0.99999f;
  const LiveFrameTime t = live_frame_time(p);
  EXPECT_EQ(t.seconds_of_day, 1);
  EXPECT_EQ(t.milliframes, 0);
}

// Found by fuzz_livelink: a rate of huge numerator and denominator overflowed int.
TEST(LiveTime, AHugeRateFractionDoesNotOverflow) {
  LiveLinkPacket p;
  p.rate_numerator = 2021155170;
  p.rate_denominator = 1769340929;
  p.frame_number = 5;
  const LiveFrameTime t = live_frame_time(p);
  EXPECT_EQ(t.rate, 2);
  EXPECT_EQ(t.seconds_of_day, 2);
  EXPECT_EQ(t.milliframes, 1000);
}

struct Judged {
  std::vector<FrameVerdict> verdicts;
  std::vector<std::array<float, kLiveLinkValues>> values;
};

Judged judge(LiveSubject& s, const std::vector<LiveLinkPacket>& frames) {
  Judged j;
  for (LiveLinkPacket p : frames) {
    j.verdicts.push_back(s.accept(p, live_frame_time(p)));
    j.values.push_back(p.values);
  }
  return j;
}

TEST(LiveSubject, DropsDuplicatesAndLateFramesAndResetsOnRestartsAndGaps) {
  auto model = live_test::small_cleaner();
  const std::vector<std::size_t> slots = model_slots(*model);
  LiveSubject s("dev", "face", model.get(), slots, WeightFormat::f32, {});
  using V = FrameVerdict;
  const Judged j = judge(s, {live_test::frame(0), live_test::frame(1), live_test::frame(1), live_test::frame(3),
                             live_test::frame(2),           // late: dropped
                             live_test::frame(4),
                             live_test::frame(4 + 60),      // a gap of a second
                             live_test::frame(65),
                             live_test::frame(0)});         // back by over a second: a restart
  EXPECT_EQ(j.verdicts, (std::vector<V>{V::new_take, V::cleaned, V::duplicate, V::cleaned, V::late, V::cleaned,
                                        V::after_gap, V::cleaned, V::new_take}));
  EXPECT_EQ(s.takes(), 2);
  // A reset frame goes on as captured (the cleaner starts at the capture), others change.
  EXPECT_EQ(j.values[6], live_test::frame(64).values);
  EXPECT_EQ(j.values[8], live_test::frame(0).values);
  EXPECT_NE(j.values[7][slots[0]], live_test::frame(65).values[slots[0]]);
  // Channels the model does not clean pass through unchanged.
  const std::set<std::size_t> cleaned(slots.begin(), slots.end());
  for (std::size_t i = 0; i < kLiveLinkValues; ++i)
    if (!cleaned.count(i)) {
      EXPECT_EQ(j.values[7][i], live_test::frame(65).values[i]) << i;
    }
}

TEST(LiveSubject, CleansAsTheStreamingCleanerDoesWithTheFramesOwnTimeSteps) {
  auto model = live_test::small_cleaner();
  const std::vector<std::size_t> slots = model_slots(*model);
  LiveSubject s("dev", "face", model.get(), slots, WeightFormat::f32, {});
  CleanerStream reference(*model);
  // Dropped frames: time steps of 1, 2 and 3 frames.
  double previous = 0;
  for (int f : {0, 1, 3, 6, 7}) {
    LiveLinkPacket p = live_test::frame(f);
    const LiveFrameTime t = live_frame_time(p);
    std::vector<float> in;
    for (std::size_t slot : slots) in.push_back(p.values[slot]);
    const std::span<const float> want = reference.step(in, f == 0 ? 0.0 : t.seconds() - previous);
    previous = t.seconds();
    s.accept(p, t);
    for (std::size_t c = 0; c < slots.size(); ++c) EXPECT_EQ(p.values[slots[c]], want[c]) << f;
  }
}

TEST(LiveSubject, TwoSubjectsInterleavedGiveWhatEachGivesAlone) {
  auto model = live_test::small_cleaner();
  const std::vector<std::size_t> slots = model_slots(*model);
  LiveSubject a("d1", "a", model.get(), slots, WeightFormat::f32, {}), b("d2", "b", model.get(), slots,
                                                                          WeightFormat::f32, {});
  LiveSubject alone("d1", "a", model.get(), slots, WeightFormat::f32, {});
  for (int f = 0; f < 20; ++f) {
    LiveLinkPacket pa = live_test::frame(f, "a"), pb = live_test::frame(100 - f * 3, "b"), solo = pa;
    a.accept(pa, live_frame_time(pa));
    b.accept(pb, live_frame_time(pb));
    alone.accept(solo, live_frame_time(solo));
    EXPECT_EQ(pa.values, solo.values) << f;
  }
}

// Values finite but near float's limit overflow the cleaner to NaN, which its state would
// carry into every later frame: the state is reset and the frame goes on as captured.
TEST(LiveSubject, ACleanedFrameThatOverflowsResetsTheStateAndGoesOnAsCaptured) {
  auto model = live_test::small_cleaner();
  const std::vector<std::size_t> slots = model_slots(*model);
  LiveSubject s("dev", "face", model.get(), slots, WeightFormat::f32, {}, /*raw=*/true);
  std::vector<LiveLinkPacket> frames;
  for (int f = 0; f < 40; ++f) {
    LiveLinkPacket p = live_test::frame(f);
    if (f == 10 || f == 11)
      for (std::size_t i = 0; i < kLiveLinkValues; ++i) p.values[i] = (i + f) % 2 ? 3e38f : -3e38f;
    frames.push_back(p);
  }
  const Judged j = judge(s, frames);
  EXPECT_NE(std::count(j.verdicts.begin(), j.verdicts.end(), FrameVerdict::nonfinite_output), 0);
  for (std::size_t f = 0; f < j.values.size(); ++f) {
    for (float v : j.values[f]) ASSERT_TRUE(std::isfinite(v)) << "frame " << f;
    if (j.verdicts[f] == FrameVerdict::nonfinite_output) {
      EXPECT_EQ(j.values[f], frames[f].values) << f;
    }
  }
  EXPECT_EQ(j.verdicts.back(), FrameVerdict::cleaned);
  EXPECT_NE(j.values.back()[slots[0]], frames.back().values[slots[0]]);  // cleaning again
}

TEST(LiveSubject, AModelChannelAPacketLacksIsNamed) {
  Generator gen(1);
  CleanerConfig c{.channels = {"jawOpen", "tongueCurl"}};
  c.layers = 1;
  c.hidden = 16;
  Cleaner m(c, gen);
  try {
    model_slots(m);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("tongueCurl"), std::string::npos) << e.what();
  }
}

TEST(LiveSubject, PacketNamesAreTheCsvsColumns) {
  std::set<std::string> packet, csv;
  for (const char* n : live_link_packet_names()) packet.insert(csv_lower(n));
  for (const std::string& n : live_link_face_columns()) csv.insert(csv_lower(n));
  EXPECT_EQ(packet, csv);
}

}  // namespace
}  // namespace mograd
