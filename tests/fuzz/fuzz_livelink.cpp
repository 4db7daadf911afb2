// libFuzzer target: the Live Link Face packet parser (train/live/livelink_packet.h) on raw
// datagrams, the bytes `mograd live` takes from the network. Any input gives a packet or a
// problem, never a read past the datagram; a packet accepted re-encodes to the same bytes
// and decodes to the same packet, and its frame time is well formed. The seeds
// (corpus/livelink) are packets recorded by LLV (tests/live/data) and near-valid ones.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "train/live/live_time.h"
#include "train/live/livelink_packet.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace mograd;
  static LiveLinkPacket packet, again;  // reused, as the relay reuses its packet
  const std::span<const std::uint8_t> bytes(data, size);
  if (decode_live_link(bytes, packet).problem != PacketProblem::none) return 0;
  std::vector<std::uint8_t> encoded;
  encode_live_link(packet, encoded);
  if (encoded.size() != size || std::memcmp(encoded.data(), data, size) != 0) std::abort();
  if (decode_live_link(encoded, again).problem != PacketProblem::none || again.subject != packet.subject ||
      again.device_id != packet.device_id || again.frame_number != packet.frame_number)
    std::abort();
  const LiveFrameTime t = live_frame_time(packet);
  if (t.milliframes < 0 || t.milliframes >= std::int64_t{t.rate} * 1000 || t.seconds_of_day < 0 || t.rate < 1)
    std::abort();
  std::string timecode;
  append_timecode(timecode, t);
  return 0;
}
