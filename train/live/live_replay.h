#pragma once
// Sends a recorded Live Link Face CSV as Live Link Face packets, each at its frame's time
// (the CSV's timecodes, not an assumed rate: dropped frames stay gaps), for tests, demos
// and for trying `mograd live` without a phone.
#include <cstdint>
#include <string>

#include "train/live/udp_socket.h"

namespace mograd {

struct LiveReplayOptions {
  std::string csv;        // a Live Link Face CSV (the app's layout)
  UdpAddress to;
  std::string subject;    // "" : the file's stem
  std::string device_id;  // "" : "mograd-replay"
  double fps = 0;         // the timecodes' rate; 0: told from the file (as mograd import does)
  double speed = 1;       // > 1 sends faster than captured
};

// Returns the number of packets sent. Throws on a malformed CSV (as mograd import would)
// before sending anything.
std::int64_t replay_live_link_csv(const LiveReplayOptions& options);

}  // namespace mograd
