#include "train/cli/synth_command.h"

#include <chrono>
#include <cstdio>
#include <fmt/format.h>
#include <map>

#include "train/cli/output_path.h"
#include "train/data/dataset_io.h"
#include "train/face/simulator.h"

namespace mograd {

void add_synth_command(CLI::App& app, SynthArgs& args) {
  CLI::App* cmd = app.add_subcommand("synth", "Simulate a dataset: clean animation, noisy tracker twins, visemes");
  cmd->add_option("--out", args.out, "The dataset to write (.h5)")->check(in_existing_directory())->required();
  cmd->add_option("--preset", args.preset, "demo (default, a few minutes) or thesis (performance ~286k frames + speech 14x40)")
      ->check(CLI::IsMember({"demo", "thesis"}));
  cmd->add_option("--seed", args.seed, "Random seed (default 1); the same seed gives the same file");
  cmd->add_option("--tracker", args.tracker,
                  "The tracker the noisy twins imitate: thesis (default; the thesis's video tracker, Table 4.1) or arkit "
                  "(an iPhone's ARKit, as Live Link Face streams it); docs/tracker-models.md")
      ->check(CLI::IsMember({"thesis", "arkit"}));
}

int run_synth(const SynthArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  Dataset ds = synth::synthesize_preset(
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
  fmt::print("{}: preset {}, seed {}, {} sequences ({} train, {} val, {} test), {} frames ({:.1f} minutes), {:.1f} s\n",
             args.out, args.preset, args.seed, ds.sequences.size(), splits["train"], splits["val"], splits["test"], frames,
             seconds / 60.0, elapsed());
  return 0;
}

}  // namespace mograd
