#pragma once
// `mograd live`: clean a live Live Link Face stream (the iPhone app → mograd → Unreal's
// Live Link), replay a recorded take as such a stream, or measure the relay's latency.
// docs/live.md tells how to set up the phone and Unreal, and what the status line means.
#include <CLI/CLI.hpp>
#include <string>

namespace mograd {

struct LiveArgs {
  std::string model;
  std::string listen = "11111", forward, record;
  double max_gap = 0.5, restart_after = 1.0, status_every = 1.0, stop_after = 0;
  int max_subjects = 16;
  bool bf16 = false, raw = false;
  // --replay
  std::string replay, to, subject, device_id;
  double fps = 0, speed = 1;
  // --selftest-latency
  bool selftest = false;
  double seconds = 10;
};

void add_live_command(CLI::App& app, LiveArgs& args);
int run_live(const LiveArgs& args);

}  // namespace mograd
