// The Live Link Face packet (train/live/livelink_packet.h): encode/decode round trips,
// packets recorded by another implementation (LLV, data/README.md) decoded to their known
// fields, the byte layout spelled out as PyLiveLinkFace's decoder reads it, and every kind of
// bad datagram refused with its reason, never read past its end.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <vector>

#include "tests/live/live_test_support.h"
#include "train/live/livelink_packet.h"

namespace mograd {
namespace {

std::vector<std::uint8_t> bytes_of(const LiveLinkPacket& p) {
  std::vector<std::uint8_t> b;
  encode_live_link(p, b);
  return b;
}

PacketProblem problem_of(const std::vector<std::uint8_t>& b) {
  LiveLinkPacket p;
  return decode_live_link(b, p).problem;
}

std::vector<std::uint8_t> read_fixture(const std::string& name) {
  std::ifstream in(std::string(MOGRAD_LIVE_DATA) + "/" + name, std::ios::binary);
  EXPECT_TRUE(in) << name;
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(LiveLinkPacket, RoundTripsEveryField) {
  LiveLinkPacket p = live_test::frame(5, "Subject Ü", "$0123456789ABCDEF0123456789ABCDEF0123");
  p.subframe = 0.4375f;
  p.rate_numerator = 30000;
  p.rate_denominator = 1001;
  p.values[3] = -0.0f;
  p.values[60] = std::numeric_limits<float>::denorm_min();
  const std::vector<std::uint8_t> b = bytes_of(p);
  ASSERT_EQ(b.size(), kLiveLinkMinBytes + p.subject.size() + p.device_id.size());
  LiveLinkPacket q;
  ASSERT_EQ(decode_live_link(b, q).problem, PacketProblem::none);
  EXPECT_EQ(q.device_id, p.device_id);
  EXPECT_EQ(q.subject, p.subject);
  EXPECT_EQ(q.frame_number, p.frame_number);
  EXPECT_EQ(q.subframe, p.subframe);
  EXPECT_EQ(q.rate_numerator, 30000);
  EXPECT_EQ(q.rate_denominator, 1001);
  for (std::size_t i = 0; i < kLiveLinkValues; ++i)
    EXPECT_EQ(std::bit_cast<std::uint32_t>(q.values[i]), std::bit_cast<std::uint32_t>(p.values[i])) << i;
  EXPECT_EQ(bytes_of(q), b);
}

// The layout as PyLiveLinkFace's decode reads it: struct '<i' at [0:4) (the version byte
// then three zero bytes of the device id's length), the id's characters at [5:41) after
// its last length byte, '!i' name length at [41:45), then '!if2ib' and '!61f'.
TEST(LiveLinkPacket, ByteLayoutIsTheOneOtherDecodersRead) {
  LiveLinkPacket p = live_test::frame(0, "iPhone", std::string(36, 'a'));
  p.frame_number = 0x01020304;
  p.subframe = 0.5f;
  p.values[0] = 1.0f;
  const std::vector<std::uint8_t> b = bytes_of(p);
  const std::vector<std::uint8_t> head = {6, 0, 0, 0, 36};
  EXPECT_TRUE(std::equal(head.begin(), head.end(), b.begin()));
  EXPECT_EQ(b[41], 0);
  EXPECT_EQ(b[44], 6);  // the name's length
  EXPECT_EQ(std::string(b.begin() + 45, b.begin() + 51), "iPhone");
  const std::vector<std::uint8_t> time = {1, 2, 3, 4, 0x3f, 0, 0, 0, 0, 0, 0, 60, 0, 0, 0, 1, 61};
  EXPECT_TRUE(std::equal(time.begin(), time.end(), b.begin() + 51));
  const std::vector<std::uint8_t> one = {0x3f, 0x80, 0, 0};  // 1.0f, big-endian
  EXPECT_TRUE(std::equal(one.begin(), one.end(), b.begin() + 68));
}

TEST(LiveLinkPacket, DecodesPacketsRecordedByLlv) {
  const float jaw_open[] = {0.07732833921909332f, 0.07771427929401398f, 0.07970184832811356f};
  for (int i = 0; i < 3; ++i) {
    const std::vector<std::uint8_t> b = read_fixture("llv_dao_" + std::to_string(i) + ".bin");
    ASSERT_EQ(b.size(), 320u);
    LiveLinkPacket p;
    const PacketCheck c = decode_live_link(b, p);
    ASSERT_EQ(c.problem, PacketProblem::none) << c.what;
    EXPECT_EQ(p.device_id, "DEADC0DE-1337-1337-1337-CAFEBABE");
    EXPECT_EQ(p.subject, "LLV Default Device");
    EXPECT_EQ(p.frame_number, 5375735 + i);
    EXPECT_EQ(p.rate_numerator, 60);
    EXPECT_EQ(p.rate_denominator, 1);
    EXPECT_GE(p.subframe, 0.12f);
    EXPECT_LT(p.subframe, 0.124f);
    EXPECT_EQ(p.values[17], jaw_open[i]);  // JawOpen is value 17 in the packet's order
    EXPECT_EQ(bytes_of(p), b) << "re-encoding a recorded packet gives its bytes";
  }
}

TEST(LiveLinkPacket, RefusesEveryBadDatagramWithItsReason) {
  const std::vector<std::uint8_t> good = bytes_of(live_test::frame(1));
  // Every cut: truncated, never a read past the end (ASan builds check the latter).
  for (std::size_t n = 0; n < good.size(); ++n)
    EXPECT_EQ(problem_of({good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n)}), PacketProblem::truncated) << n;
  std::vector<std::uint8_t> b = good;
  b.push_back(0);
  EXPECT_EQ(problem_of(b), PacketProblem::malformed);  // a byte after the values
  EXPECT_EQ(problem_of(std::vector<std::uint8_t>(kLiveLinkMaxBytes + 1, 6)), PacketProblem::oversized);
  b = good;
  b[0] = 5;
  EXPECT_EQ(problem_of(b), PacketProblem::wrong_version);
  b = good;
  b[1] = 0x7f;  // a device id of 2 GB
  EXPECT_EQ(problem_of(b), PacketProblem::oversized);
  b.assign(good.begin(), good.begin() + 100);
  b[4] = 200;  // a longer id than the datagram holds
  EXPECT_EQ(problem_of(b), PacketProblem::truncated);

  LiveLinkPacket p = live_test::frame(1);
  const std::size_t time_at = 1 + 4 + p.device_id.size() + 4 + p.subject.size();
  b = good;
  b[time_at + 16] = 60;  // value count
  EXPECT_EQ(problem_of(b), PacketProblem::malformed);
  p.frame_number = -1;
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::malformed);
  p = live_test::frame(1);
  p.subframe = 1.0f;
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::malformed);
  p.subframe = std::nanf("");
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::malformed);
  p = live_test::frame(1);
  p.rate_numerator = 0;
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::malformed);
  p.rate_numerator = 60;
  p.rate_denominator = -1;
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::malformed);
  p = live_test::frame(1);
  p.values[40] = std::nanf("");
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::nonfinite);
  p.values[40] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(problem_of(bytes_of(p)), PacketProblem::nonfinite);

  p = live_test::frame(1, std::string(kLiveLinkMaxName + 1, 's'));
  std::vector<std::uint8_t> out;
  EXPECT_THROW(encode_live_link(p, out), Error);
}

TEST(LiveLinkPacket, NamesAreTheCsvColumnsInUnrealsOrder) {
  const auto& names = live_link_packet_names();
  EXPECT_STREQ(names[15], "JawLeft");  // the CSV has JawRight first; the packet follows EARFaceBlendShape
  EXPECT_STREQ(names[17], "JawOpen");
  EXPECT_STREQ(names[52], "HeadYaw");
  EXPECT_STREQ(names[60], "RightEyeRoll");
}

}  // namespace
}  // namespace mograd
