#include "train/cli/corpus_eval_command.h"

#include <cmath>
#include <filesystem>
#include <fmt/format.h>

#include "tensor/error.h"
#include "train/cli/output_path.h"
#include "train/cli/result_record.h"
#include "train/cli/result_table.h"
#include "train/data/dataset_io.h"
#include "train/data/takes.h"
#include "train/eval/realism.h"
#include "train/eval/realism_figure.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

// A real capture on the corpus's channels (channels it lacks are 0, and so out of the
// channels the comparison measures: they do not move).
MotionSet read_capture(const std::string& path, const std::vector<std::string>& channels, double fps) {
  MotionSet set;
  set.channels = channels;
  for (const Sequence& take : read_takes(path, channels, fps)) append_motion(set, motion_of_take(take.time, take.clean, channels));
  return set;
}

bool is_per_channel(const std::string& name) {
  return name.starts_with("slope_") || name.starts_with("mean_") ||
         (name.starts_with("power_below_2hz_") && name != "power_below_2hz_median");
}

std::string number(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "-"; }

// A row per statistic: each capture's value, the real takes' bootstrap spread, the corpus's
// clean and noisy tracks and their verdicts. Every row, or those that are not per channel.
ResultTable realism_table(const RealismReport& r, bool per_channel) {
  std::vector<ResultTable::Column> columns{{"statistic", "statistic", -28}};
  for (std::size_t i = 0; i < r.captures.size(); ++i)
    columns.push_back({fmt::format("real_{}", i + 1), fmt::format("real {}", i + 1), 9, -4});
  columns.insert(columns.end(), {{"spread_lo", ""}, {"spread_hi", ""}, {"", "real spread", 21}, {"clean", "clean", 9, -4},
                                 {"clean_verdict", "verdict", -7}, {"noisy", "noisy", 9, -4}, {"noisy_verdict", "verdict", -7}});
  ResultTable t("realism",
                fmt::format("Statistics against the real spread (spectra and correlations over the {} channels the real takes move)",
                            r.spectral_channels.size()),
                std::move(columns));
  for (const RealismRow& row : r.rows) {
    if (!per_channel && is_per_channel(row.name)) continue;
    std::vector<ResultTable::Cell> cells{row.name};
    for (double v : row.real) cells.push_back(v);
    const std::string spread = std::isfinite(row.spread.lo) ? fmt::format("[{}, {}]", number(row.spread.lo), number(row.spread.hi)) : "-";
    cells.insert(cells.end(), {row.spread.lo, row.spread.hi, spread, row.clean, realism_verdict_name(row.clean_verdict), row.noisy,
                               realism_verdict_name(row.noisy_verdict)});
    t.add(std::move(cells));
  }
  return t;
}

// --json: every statistic, then a summary line; the text: the per-channel ones with --per-channel.
void print_report(const RealismReport& r, const std::string& data, double clean_minutes, double noisy_minutes,
                  const std::vector<double>& capture_minutes, bool per_channel, bool json) {
  if (!json) {
    fmt::print("corpus realism: {} (clean {:.1f} min, noisy {:.1f} min at {} Hz) against {} real capture{}\n", data,
               clean_minutes, noisy_minutes, kRealismHz, r.captures.size(), r.captures.size() == 1 ? "" : "s");
    for (std::size_t i = 0; i < r.captures.size(); ++i)
      fmt::print("  real {}: {} ({:.2f} min)\n", i + 1, r.captures[i], capture_minutes[i]);
    if (r.quantum > 0)
      fmt::print("  the captures' values lie on a grid of 1/{:.0f}: the corpus is measured rounded to it\n", 1 / r.quantum);
  }
  realism_table(r, per_channel || json).print(json);
  if (!per_channel && !json) fmt::print("(per-channel spectra: --per-channel, or --json)\n");
  const auto counted = [](std::size_t inside, std::size_t measured) {
    return fmt::format("{} of {} statistics", inside, measured);
  };
  ResultRecord summary("\ninside the real spread");
  summary.field("table", "", "realism_summary")
      .field("captures", "", fmt::format("{}", fmt::join(r.captures, ";")))
      .field("clean_inside", "clean", static_cast<long long>(r.inside(false)), counted(r.inside(false), r.measured(false)))
      .field("clean_measured", "", static_cast<long long>(r.measured(false)))
      .field("noisy_inside", "noisy", static_cast<long long>(r.inside(true)), counted(r.inside(true), r.measured(true)))
      .field("noisy_measured", "", static_cast<long long>(r.measured(true)))
      .field("quantum", "", r.quantum);
  summary.print(json);
}

}  // namespace

void add_corpus_eval_command(CLI::App& eval, CorpusEvalArgs& a) {
  CLI::App* cmd = eval.add_subcommand("corpus", "How far a corpus's clean and noisy tracks are from real captures: "
                                                "blinks, speeds, stillness, spectra, channel coupling");
  cmd->add_option("--data", a.data, "The corpus (.h5, e.g. from mograd synth)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--real", a.real, "A real capture: Live Link Face or plain CSV, or a dataset (.h5) of takes (repeat for more)")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--fps", a.fps, "Live Link Face captures: their capture rate (default: told from the timecodes)")
      ->check(positive_number());
  cmd->add_option("--svg", a.svg, "Write the distributions and spectra, overlaid, to this SVG file")->check(in_existing_directory());
  cmd->add_option("--resamples", a.resamples, "Bootstrap resamples of the real takes for the spread (default 200)")
      ->check(integer_in(20, 100000));
  cmd->add_option("--seed", a.seed, "Seed of the bootstrap (default 1)")->check(non_negative_integer());
  cmd->add_flag("--per-channel", a.per_channel, "Also print each channel's spectral slope, low-band power and mean level");
  cmd->add_flag("--json", a.json, "One JSON object per statistic, then a summary");
  refuse_outputs_over_inputs(cmd, {{"--svg"}}, {"--data", "--real"});
}

int run_corpus_eval(const CorpusEvalArgs& a) {
  const Dataset corpus = read_dataset(a.data);
  const MotionSet clean = motion_of_dataset(corpus, false), noisy = motion_of_dataset(corpus, true);
  if (clean.takes.empty()) fail("{}: no sequence of 3 frames or more to measure", a.data);
  std::vector<MotionSet> captures;
  std::vector<std::string> names;
  std::vector<double> minutes;
  for (const std::string& path : a.real) {
    captures.push_back(read_capture(path, corpus.channels, a.fps));
    if (captures.back().takes.empty()) fail("{}: no take of 3 frames or more at {} Hz", path, kRealismHz);
    if (moving_channels(captures.back()).empty())
      fail("{}: none of the corpus's channels moves in it (standard deviation 0.01 or less): nothing to compare with",
           path);
    names.push_back(std::filesystem::path(path).filename().string());
    minutes.push_back(captures.back().minutes());
  }
  const RealismReport report = compare_realism(clean, noisy, captures, names, a.resamples, a.seed);
  print_report(report, a.data, clean.minutes(), noisy.minutes(), minutes, a.per_channel, a.json);
  if (!a.svg.empty()) {
    std::vector<NamedMotion> sets{{"clean", &clean}};
    if (!noisy.takes.empty()) sets.push_back({"noisy", &noisy});
    for (std::size_t i = 0; i < captures.size(); ++i) sets.push_back({names[i], &captures[i]});
    svg::write_svg_file(a.svg, svg::render_svg(realism_figure(sets, report.spectral_channels,
                                                              "corpus " + std::filesystem::path(a.data).filename().string()
                                                              + " against real captures")));
    if (!a.json) fmt::print("wrote {}\n", a.svg);
  }
  return 0;
}

}  // namespace mograd
