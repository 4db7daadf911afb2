#pragma once
// The Live Link Face UDP packet: one captured frame, as the iPhone app streams it to Unreal
// Engine's Live Link (UDP port 11111 by default). docs/live.md gives the sources this
// layout was checked against. Every integer is big-endian except that the version is one
// byte; the strings are length-prefixed UTF-8 without a terminator.
//
//   bytes      field
//   1          packet version (6)
//   4 + n      device id: n (uint32), then n bytes
//   4 + m      subject name: m (uint32), then m bytes
//   4          frame number (int32)         the frame time, Unreal's FQualifiedFrameTime:
//   4          subframe (float32, [0, 1))   (frame number + subframe) frames at
//   4          rate numerator (int32)       numerator / denominator frames per second
//   4          rate denominator (int32)
//   1          value count (61)
//   61 × 4     values (float32): the 52 ARKit blendshapes in Unreal's EARFaceBlendShape
//              order, then head yaw, pitch, roll and each eye's yaw, pitch, roll (radians)
//
// decode_live_link never allocates once the packet's strings have grown to their sizes,
// and never reads past the datagram: any byte sequence gives a packet or a problem.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mograd {

inline constexpr std::uint8_t kLiveLinkVersion = 6;
inline constexpr std::size_t kLiveLinkValues = 61;
// Unreal's receiver sizes its buffer for 256 characters of each name.
inline constexpr std::size_t kLiveLinkMaxName = 256;
inline constexpr std::size_t kLiveLinkMinBytes = 1 + 4 + 4 + 16 + 1 + 4 * kLiveLinkValues;
inline constexpr std::size_t kLiveLinkMaxBytes = kLiveLinkMinBytes + 2 * kLiveLinkMaxName;
// Blendshapes are 0 to 1 and rotations radians: a value beyond this is no capture, and values
// near float's limit overflow the cleaner's arithmetic.
inline constexpr float kLiveLinkMaxValue = 1000.0f;

// The value names in packet order (PascalCase, as the CSV's header spells them).
const std::array<const char*, kLiveLinkValues>& live_link_packet_names();

struct LiveLinkPacket {
  std::uint8_t version = kLiveLinkVersion;
  std::string device_id, subject;
  std::int32_t frame_number = 0;
  float subframe = 0;
  std::int32_t rate_numerator = 60, rate_denominator = 1;
  std::array<float, kLiveLinkValues> values{};
};

// Why a datagram is not a frame, in the order decode_live_link checks.
enum class PacketProblem {
  none,
  truncated,      // ends before a field it announces
  oversized,      // longer than any packet can be, or a name over kLiveLinkMaxName
  wrong_version,  // a first byte other than kLiveLinkVersion
  malformed,      // a value count other than 61, a bad frame time, bytes after the values,
                  // a value beyond ±kLiveLinkMaxValue
  nonfinite,      // a value that is NaN or infinite
};
const char* packet_problem_name(PacketProblem p);  // "truncated", ...

struct PacketCheck {
  PacketProblem problem = PacketProblem::none;
  const char* what = "";  // what was wrong, for the log (static text)
};

// Reads `bytes` into `out` (its strings' storage reused). On a problem `out` is left
// partly written.
PacketCheck decode_live_link(std::span<const std::uint8_t> bytes, LiveLinkPacket& out);
// The bytes of `packet` into `out` (resized; its storage reused). Names longer than
// kLiveLinkMaxName are a mograd::Error.
void encode_live_link(const LiveLinkPacket& packet, std::vector<std::uint8_t>& out);

}  // namespace mograd
