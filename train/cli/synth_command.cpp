#include "train/cli/synth_command.h"

#include <chrono>
#include <cstdio>
#include <fmt/format.h>
#include <map>

#include <set>

#include "tensor/error.h"
#include "train/cli/number_checks.h"
#include "train/cli/output_path.h"
#include "train/data/dataset_io.h"
#include "train/data/takes.h"
#include "train/face/simulator.h"

namespace mograd {
namespace {

// --from: each take a test sequence of the performance group (where `mograd eval cleaner`
// looks), its noisy twin the tracker model's reading of it, drawn with a seed of its own.
Dataset tracked_takes(const SynthArgs& args) {
  const Rig rig = standard_rig();
  Dataset ds;
  ds.channels = rig.channel_names();
  ds.rig = rig.to_data();
  Generator master(args.seed);
  std::set<std::string> ids;
  for (const std::string& path : args.from)
    for (Sequence& take : read_takes(path, ds.channels)) {
      if (take.frames() < 2) fail("{}: take '{}' has {} frame(s), the tracker needs 2 or more", path, take.id, take.frames());
      if (!ids.insert(take.id).second) fail("{}: a take named '{}' came from another file already", path, take.id);
      take.split = "test";
      take.group = "performance";
      if (take.subject.empty()) take.subject = take.id;
      Generator g(master.next_u64());
      take.noisy = synth::apply_tracker(rig, take.clean, take.fps, synth::sample_tracker_params(g, synth::parse_tracker_model(args.tracker)), g);
      ds.sequences.push_back(std::move(take));
    }
  return ds;
}

}  // namespace

void add_synth_command(CLI::App& app, SynthArgs& args) {
  CLI::App* cmd = app.add_subcommand("synth", "Simulate a dataset: clean animation, noisy tracker twins, visemes");
  cmd->add_option("--out", args.out, "The dataset to write (.h5)")->check(in_existing_directory())->required();
  CLI::Option* preset =
      cmd->add_option("--preset", args.preset, "demo (default, a few minutes) or thesis (performance ~286k frames + speech 14x40)")
          ->check(CLI::IsMember({"demo", "thesis"}));
  cmd->add_option("--from", args.from,
                  "Instead of a preset: these takes (CSV, or a dataset's clean tracks) as the clean tracks, each a test "
                  "sequence whose noisy twin is the tracker's reading of it (repeat for more)")
      ->check(CLI::ExistingFile)
      ->excludes(preset);
  cmd->add_option("--seed", args.seed, "Random seed (default 1); the same seed gives the same file")
      ->check(non_negative_integer());
  cmd->add_option("--tracker", args.tracker,
                  "The tracker the noisy twins imitate: thesis (default; the thesis's video tracker, Table 4.1) or arkit "
                  "(an iPhone's ARKit, as Live Link Face streams it); docs/tracker-models.md")
      ->check(CLI::IsMember({"thesis", "arkit"}));
  refuse_outputs_over_inputs(cmd, {{"--out"}}, {"--from"});
}

int run_synth(const SynthArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  Dataset ds = !args.from.empty() ? tracked_takes(args)
                                  : synth::synthesize_preset(
                                        args.preset, args.seed,
                                        [&](const std::string& line) {
                                          fmt::print("[synth {:6.1f}s] {}\n", elapsed(), line);
                                          std::fflush(stdout);
                                        },
                                        synth::parse_tracker_model(args.tracker));
  std::int64_t frames = 0;
  double seconds = 0.0;
  std::map<std::string, int> splits;
  for (const Sequence& s : ds.sequences) {
    frames += s.frames();
    seconds += static_cast<double>(s.frames()) / s.fps;
    ++splits[s.split];
  }
  if (args.preset == "thesis") {
    fmt::print("[synth {:6.1f}s] writing {}\n", elapsed(), args.out);
    std::fflush(stdout);
  }
  write_dataset(args.out, ds);
  fmt::print("{}: {}, tracker {}, seed {}, {} sequences ({} train, {} val, {} test), {} frames ({:.1f} minutes), {:.1f} s\n",
             args.out, args.from.empty() ? "preset " + args.preset : fmt::format("{} take(s)", ds.sequences.size()),
             args.tracker, args.seed, ds.sequences.size(), splits["train"], splits["val"], splits["test"], frames,
             seconds / 60.0, elapsed());
  return 0;
}

}  // namespace mograd
