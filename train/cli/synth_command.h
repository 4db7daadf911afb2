#pragma once
// `mograd synth`: write a simulated dataset (train/face/simulator.h) — clean tracks, noisy
// tracker-like twins and per-frame visemes — for the demo or the thesis-sized preset; or, with
// --from, a user's takes as the clean tracks with the tracker model's reading of them.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace mograd {

struct SynthArgs {
  std::string out, preset = "demo", tracker = "thesis";
  std::vector<std::string> from;  // takes to read as clean tracks instead of a preset
  std::uint64_t seed = 1;
};

void add_synth_command(CLI::App& app, SynthArgs& args);
int run_synth(const SynthArgs& args);

}  // namespace mograd
