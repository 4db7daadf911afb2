#pragma once
// One subject (a device's face) of a live session: its own cleaner state and clock. Each
// frame is judged against the subject's previous one before it is cleaned:
//   - the same time again: a duplicate, dropped;
//   - earlier by less than `restart_after`: late (reordered on the network), dropped;
//   - earlier by more, or later by more than `max_gap`: the sender restarted or lost its
//     connection for a while, so the cleaner's past no longer applies: its state is reset
//     and the frame starts a new take (passed on as captured, as the first frame is);
//   - otherwise cleaned with Δt = the time since the previous frame.
// A cleaned frame that is not finite (values huge enough to overflow the cleaner's
// arithmetic) would poison every later frame through the state: the state is reset and the
// frame goes on as captured.
// Times come from live_frame_time; a timecode that wraps at midnight is a step forward.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "train/live/live_time.h"
#include "train/live/livelink_packet.h"
#include "train/models/cleaner_stream.h"

namespace mograd {

struct LiveTiming {
  double max_gap = 0.5;        // seconds: a longer step forward resets the state
  double restart_after = 1.0;  // seconds: a longer step back is a restarted sender
};

enum class FrameVerdict { cleaned, new_take, after_gap, duplicate, late, nonfinite_output };

// Where the model's channels sit among the packet's values (case-insensitive names); throws
// naming the channels a packet does not carry.
std::vector<std::size_t> model_slots(const Cleaner& model);

class LiveSubject {
 public:
  // `model`: null passes frames through unchanged (a relay or recorder without cleaning).
  // `raw`: send the estimate unclipped (default: clipped to [0, 1], as mograd clean writes).
  LiveSubject(std::string device_id, std::string subject, Cleaner* model, std::span<const std::size_t> slots,
              WeightFormat format, LiveTiming timing, bool raw = false);
  bool is(const LiveLinkPacket& p) const { return p.device_id == device_id_ && p.subject == subject_; }
  const std::string& subject() const { return subject_; }
  const std::string& device_id() const { return device_id_; }
  // Judges `p` at time `t`; when not dropped, rewrites the model's channels of p.values
  // with their cleaned values.
  FrameVerdict accept(LiveLinkPacket& p, const LiveFrameTime& t);
  std::int64_t takes() const { return takes_; }  // 1 after the first frame
  std::int64_t last_seen_ns = 0;                  // the relay's clock, for eviction

 private:
  std::string device_id_, subject_;
  std::unique_ptr<CleanerStream> stream_;
  std::vector<std::size_t> slots_;
  std::vector<std::string> channels_;  // the model's, for naming a non-finite value
  std::vector<float> frame_;
  LiveTiming timing_;
  bool raw_;
  bool started_ = false;
  double previous_ = 0, day_ = 0;
  std::int64_t takes_ = 0;
};

}  // namespace mograd
