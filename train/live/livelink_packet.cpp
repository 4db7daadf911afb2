#include "train/live/livelink_packet.h"

#include <bit>
#include <cmath>
#include <cstring>

#include "tensor/error.h"

namespace mograd {

const std::array<const char*, kLiveLinkValues>& live_link_packet_names() {
  static const std::array<const char*, kLiveLinkValues> names = {
      "EyeBlinkLeft",     "EyeLookDownLeft",   "EyeLookInLeft",      "EyeLookOutLeft",      "EyeLookUpLeft",
      "EyeSquintLeft",    "EyeWideLeft",       "EyeBlinkRight",      "EyeLookDownRight",    "EyeLookInRight",
      "EyeLookOutRight",  "EyeLookUpRight",    "EyeSquintRight",     "EyeWideRight",        "JawForward",
      "JawLeft",          "JawRight",          "JawOpen",            "MouthClose",          "MouthFunnel",
      "MouthPucker",      "MouthLeft",         "MouthRight",         "MouthSmileLeft",      "MouthSmileRight",
      "MouthFrownLeft",   "MouthFrownRight",   "MouthDimpleLeft",    "MouthDimpleRight",    "MouthStretchLeft",
      "MouthStretchRight", "MouthRollLower",   "MouthRollUpper",     "MouthShrugLower",     "MouthShrugUpper",
      "MouthPressLeft",   "MouthPressRight",   "MouthLowerDownLeft", "MouthLowerDownRight", "MouthUpperUpLeft",
      "MouthUpperUpRight", "BrowDownLeft",     "BrowDownRight",      "BrowInnerUp",         "BrowOuterUpLeft",
      "BrowOuterUpRight", "CheekPuff",         "CheekSquintLeft",    "CheekSquintRight",    "NoseSneerLeft",
      "NoseSneerRight",   "TongueOut",         "HeadYaw",            "HeadPitch",           "HeadRoll",
      "LeftEyeYaw",       "LeftEyePitch",      "LeftEyeRoll",        "RightEyeYaw",         "RightEyePitch",
      "RightEyeRoll"};
  return names;
}

const char* packet_problem_name(PacketProblem p) {
  switch (p) {
    case PacketProblem::none: return "none";
    case PacketProblem::truncated: return "truncated";
    case PacketProblem::oversized: return "oversized";
    case PacketProblem::wrong_version: return "wrong_version";
    case PacketProblem::malformed: return "malformed";
    case PacketProblem::nonfinite: return "nonfinite";
  }
  return "?";
}

namespace {

// A cursor over the datagram that refuses to read past its end.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> b) : b_(b) {}
  bool has(std::size_t n) const { return b_.size() - at_ >= n; }
  std::size_t left() const { return b_.size() - at_; }
  std::uint8_t u8() { return b_[at_++]; }
  std::uint32_t u32() {
    const std::uint32_t v = (std::uint32_t{b_[at_]} << 24) | (std::uint32_t{b_[at_ + 1]} << 16) |
                            (std::uint32_t{b_[at_ + 2]} << 8) | std::uint32_t{b_[at_ + 3]};
    at_ += 4;
    return v;
  }
  float f32() { return std::bit_cast<float>(u32()); }
  void chars(std::size_t n, std::string& out) {
    out.assign(reinterpret_cast<const char*>(b_.data() + at_), n);
    at_ += n;
  }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t at_ = 0;
};

PacketCheck problem(PacketProblem p, const char* what) { return {p, what}; }

PacketCheck read_name(Reader& r, std::string& out, const char* truncated, const char* too_long) {
  if (!r.has(4)) return problem(PacketProblem::truncated, truncated);
  const std::uint32_t n = r.u32();
  if (n > kLiveLinkMaxName) return problem(PacketProblem::oversized, too_long);
  if (!r.has(n)) return problem(PacketProblem::truncated, truncated);
  r.chars(n, out);
  return {};
}

void put_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

}  // namespace

PacketCheck decode_live_link(std::span<const std::uint8_t> bytes, LiveLinkPacket& out) {
  if (bytes.size() > kLiveLinkMaxBytes) return problem(PacketProblem::oversized, "longer than the largest packet");
  Reader r(bytes);
  if (!r.has(1)) return problem(PacketProblem::truncated, "empty datagram");
  out.version = r.u8();
  if (out.version != kLiveLinkVersion) return problem(PacketProblem::wrong_version, "the version byte is not 6");
  if (PacketCheck c = read_name(r, out.device_id, "ends in the device id", "a device id over 256 bytes");
      c.problem != PacketProblem::none)
    return c;
  if (PacketCheck c = read_name(r, out.subject, "ends in the subject name", "a subject name over 256 bytes");
      c.problem != PacketProblem::none)
    return c;
  if (!r.has(17)) return problem(PacketProblem::truncated, "ends in the frame time");
  out.frame_number = static_cast<std::int32_t>(r.u32());
  out.subframe = r.f32();
  out.rate_numerator = static_cast<std::int32_t>(r.u32());
  out.rate_denominator = static_cast<std::int32_t>(r.u32());
  const std::uint8_t count = r.u8();
  if (out.frame_number < 0) return problem(PacketProblem::malformed, "a negative frame number");
  if (!(out.subframe >= 0.0f && out.subframe < 1.0f)) return problem(PacketProblem::malformed, "a subframe outside [0, 1)");
  if (out.rate_numerator <= 0 || out.rate_denominator <= 0 ||
      out.rate_numerator > 1000 * static_cast<std::int64_t>(out.rate_denominator) ||
      out.rate_numerator < out.rate_denominator)
    return problem(PacketProblem::malformed, "a frame rate outside 1 to 1000 frames per second");
  if (count != kLiveLinkValues) return problem(PacketProblem::malformed, "a value count other than 61");
  if (!r.has(4 * kLiveLinkValues)) return problem(PacketProblem::truncated, "ends in the values");
  bool finite = true, bounded = true;
  for (float& v : out.values) {
    v = r.f32();
    finite = finite && std::isfinite(v);
    bounded = bounded && !(std::fabs(v) > kLiveLinkMaxValue);
  }
  if (r.left() != 0) return problem(PacketProblem::malformed, "bytes after the values");
  if (!finite) return problem(PacketProblem::nonfinite, "a value that is NaN or infinite");
  if (!bounded) return problem(PacketProblem::malformed, "a value beyond ±1000 (blendshapes are 0 to 1, rotations radians)");
  return {};
}

void encode_live_link(const LiveLinkPacket& p, std::vector<std::uint8_t>& out) {
  if (p.device_id.size() > kLiveLinkMaxName || p.subject.size() > kLiveLinkMaxName)
    fail("[live] a device id or subject name of {} bytes: a packet holds at most {}",
         std::max(p.device_id.size(), p.subject.size()), kLiveLinkMaxName);
  out.resize(kLiveLinkMinBytes + p.device_id.size() + p.subject.size());
  std::uint8_t* w = out.data();
  *w++ = p.version;
  for (const std::string* s : {&p.device_id, &p.subject}) {
    put_u32(w, static_cast<std::uint32_t>(s->size()));
    std::memcpy(w + 4, s->data(), s->size());
    w += 4 + s->size();
  }
  put_u32(w, static_cast<std::uint32_t>(p.frame_number));
  put_u32(w + 4, std::bit_cast<std::uint32_t>(p.subframe));
  put_u32(w + 8, static_cast<std::uint32_t>(p.rate_numerator));
  put_u32(w + 12, static_cast<std::uint32_t>(p.rate_denominator));
  w[16] = static_cast<std::uint8_t>(kLiveLinkValues);
  w += 17;
  for (float v : p.values) {
    put_u32(w, std::bit_cast<std::uint32_t>(v));
    w += 4;
  }
}

}  // namespace mograd
