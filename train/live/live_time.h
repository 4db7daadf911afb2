#pragma once
// A packet's frame time as the Live Link Face app writes it in its CSV: the timecode
// HH:MM:SS:FF.fff at the packet's rate, frames in milliframes (the CSV's three decimals),
// and its seconds computed exactly as CsvClock computes a CSV row's. So a take cleaned
// live and the same take's CSV cleaned by `mograd clean` see the same time steps, bit for
// bit (docs/live.md); a thousandth of a frame is far below what the cleaner resolves.
//
// Timecode seconds count frames at the nominal integer rate (the rate rounded up: a
// 30000/1001 stream counts 30 frames per timecode second), as non-drop-frame timecode does.
#include <cstdint>
#include <string>

#include "train/live/livelink_packet.h"

namespace mograd {

struct LiveFrameTime {
  std::int64_t seconds_of_day = 0;  // whole timecode seconds (a day or more is kept)
  std::int64_t milliframes = 0;     // frames into that second, × 1000, below rate × 1000
  int rate = 60;                    // nominal frames per timecode second
  // day + seconds_of_day + milliframes / 1000 / rate, in CsvClock's order of operations
  // (`day`: the days the timecode has wrapped, in seconds)
  double seconds(double day = 0) const;
};

LiveFrameTime live_frame_time(const LiveLinkPacket& p);
// The inverse, for the replayer: the frame number and subframe of a timecode
// (seconds_of_day, frame number with its fraction) at `rate` frames per second.
void set_live_frame_time(LiveLinkPacket& p, std::int64_t seconds_of_day, double frame, int rate);

// "HH:MM:SS:FF.fff" (hours modulo 24), appended to `out`.
void append_timecode(std::string& out, const LiveFrameTime& t);

}  // namespace mograd
