#include "train/live/live_command.h"

#include <fmt/format.h>

#include <memory>

#include "tensor/error.h"
#include "tensor/random.h"
#include "train/face/rig.h"
#include "train/live/latency_selftest.h"
#include "train/live/live_relay.h"
#include "train/live/live_replay.h"
#include "train/loop/stop_signal.h"
#include "train/models/cleaner_training.h"
#include "train/cli/number_checks.h"

namespace mograd {

namespace {

WeightFormat format_of(const LiveArgs& a) { return a.bf16 ? WeightFormat::bf16 : WeightFormat::f32; }

int replay(const LiveArgs& a) {
  if (a.to.empty()) fail("[live] --replay {}: give --to HOST:PORT (where mograd live or Unreal listens)", a.replay);
  LiveReplayOptions o;
  o.csv = a.replay;
  o.to = parse_udp_address(a.to, "--to", false);
  o.subject = a.subject;
  o.device_id = a.device_id;
  o.fps = a.fps;
  o.speed = a.speed;
  const std::int64_t n = replay_live_link_csv(o);
  fmt::print("replay: {} frames of {} sent to {}\n", n, a.replay, o.to.text);
  return 0;
}

int selftest(const LiveArgs& a) {
  Generator gen(1);
  std::shared_ptr<Cleaner> model;
  if (!a.model.empty()) {
    model = load_cleaner(a.model, gen);
  } else {
    // Latency does not depend on the weights: an untrained cleaner of the thesis's size
    // (CleanerConfig's defaults) on the standard rig's channels.
    model = std::make_shared<Cleaner>(CleanerConfig{.channels = standard_rig().channel_names()}, gen);
  }
  model->eval();
  LatencySelftestOptions o;
  o.seconds = a.seconds;
  o.fps = a.fps > 0 ? a.fps : 60;
  o.format = format_of(a);
  const LatencySelftestResult r = run_latency_selftest(*model, o);
  fmt::print("{}", r.describe(*model, o));
  return r.frames_forwarded == r.frames_sent ? 0 : 1;
}

}  // namespace

void add_live_command(CLI::App& app, LiveArgs& a) {
  CLI::App* cmd = app.add_subcommand(
      "live", "Clean a live iPhone capture: Live Link Face packets in, cleaned packets out to Unreal's Live Link");
  cmd->add_option("--model", a.model, "The cleaner checkpoint (mograd train cleaner); none: frames pass unchanged")
      ->check(CLI::ExistingFile);
  cmd->add_option("--listen", a.listen, "[ADDRESS:]PORT to receive the phone's packets on (default 11111, every interface)");
  cmd->add_option("--forward", a.forward, "HOST:PORT to send cleaned packets to (Unreal's Live Link source)");
  cmd->add_option("--record", a.record,
                  "A directory: each subject's takes written there as Live Link Face CSV, raw and cleaned, flushed "
                  "every second")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--max-gap", a.max_gap, "Seconds: a longer pause in a subject's frames restarts its cleaner (default 0.5)")
      ->check(positive_number());
  cmd->add_option("--restart-after", a.restart_after,
                  "Seconds: a frame this far before the previous one is a restarted sender (a new take); nearer, a "
                  "late frame (dropped). Default 1")
      ->check(positive_number());
  cmd->add_option("--max-subjects", a.max_subjects, "Subjects cleaned at once (default 16)")->check(integer_in(1, 256));
  cmd->add_option("--status-every", a.status_every, "Seconds between status lines (default 1; 0: none)")
      ->check(non_negative_number());
  cmd->add_option("--stop-after", a.stop_after, "Stop after this many seconds (default: run until SIGINT or SIGTERM)")
      ->check(non_negative_number());
  cmd->add_flag("--bf16", a.bf16, "Stream the network's weights as bfloat16 (as mograd clean --bf16)");
  cmd->add_flag("--raw", a.raw, "Send the cleaner's estimate unclipped (as mograd clean --raw; default: clipped to [0, 1])");
  cmd->add_option("--replay", a.replay, "Instead: send this Live Link Face CSV as packets, at its own frame times")
      ->check(CLI::ExistingFile);
  cmd->add_option("--to", a.to, "With --replay: HOST:PORT to send to");
  cmd->add_option("--subject", a.subject, "With --replay: the subject name (default: the file's stem)");
  cmd->add_option("--device-id", a.device_id, "With --replay: the device id (default mograd-replay)");
  cmd->add_option("--fps", a.fps, "With --replay: the timecodes' rate (default: told from the file); with "
                                  "--selftest-latency: the frame rate (default 60)")
      ->check(positive_number());
  cmd->add_option("--speed", a.speed, "With --replay: play this many times faster (default 1)")->check(positive_number());
  cmd->add_flag("--selftest-latency", a.selftest,
                "Instead: measure the relay on 127.0.0.1 (latency, CPU) with --model or an untrained thesis-sized "
                "cleaner, for --seconds");
  cmd->add_option("--seconds", a.seconds, "With --selftest-latency: how long to stream (default 10)")
      ->check(positive_number());
  cmd->footer(
      "Examples:\n"
      "  mograd live --model cleaner.h5 --listen 11112 --forward 127.0.0.1:11111 --record takes/\n"
      "      (the phone sends to this machine's port 11112; Unreal listens on its own 11111)\n"
      "  mograd live --replay take.csv --to 127.0.0.1:11112\n"
      "  mograd live --selftest-latency");
}

int run_live(const LiveArgs& a) {
  if (!a.replay.empty()) return replay(a);
  if (a.selftest) return selftest(a);
  if (a.forward.empty() && a.record.empty())
    fail("[live] give --forward HOST:PORT (Unreal's Live Link), --record DIR, or both");
  Generator gen(1);
  std::shared_ptr<Cleaner> model;
  if (!a.model.empty()) {
    model = load_cleaner(a.model, gen);
    model->eval();
  }
  LiveRelayOptions o;
  o.listen = parse_udp_address(a.listen, "--listen", true);
  if (!a.forward.empty()) o.forward = parse_udp_address(a.forward, "--forward", false);
  o.record_dir = a.record;
  o.timing = {.max_gap = a.max_gap, .restart_after = a.restart_after};
  o.max_subjects = static_cast<std::size_t>(a.max_subjects);
  o.format = format_of(a);
  o.raw = a.raw;
  o.status_every = a.status_every;
  StopSignals signals;
  LiveRelay relay(model.get(), o, stderr);
  const std::int64_t end = a.stop_after > 0 ? steady_ns() + static_cast<std::int64_t>(a.stop_after * 1e9) : 0;
  relay.run([&] { return StopSignals::requested() != 0 || (end != 0 && steady_ns() >= end); });
  if (const int s = StopSignals::requested()) fmt::print(stderr, "live: {}: stopped, recordings flushed\n", signal_name(s));
  fmt::print("{}", relay.summary());
  std::fflush(stdout);
  return 0;
}

}  // namespace mograd
