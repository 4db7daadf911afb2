#include "train/cli/dataset_commands.h"

#include <filesystem>
#include <fmt/format.h>
#include <map>
#include <set>

#include "tensor/cpu_features.h"
#include "tensor/error.h"
#include "train/cli/number_checks.h"
#include "train/cli/output_path.h"
#include "train/cli/result_record.h"
#include "train/cli/result_table.h"
#include "train/cli/take_io.h"
#include "train/data/csv.h"
#include "train/data/dataset_io.h"
#include "train/eval/corpus_stats.h"
#include "train/face/rig.h"

namespace mograd {
namespace {

CsvLayout parse_layout(const std::string& name) {
  if (name == "auto") return CsvLayout::automatic;
  if (name == "llf") return CsvLayout::live_link_face;
  if (name == "plain") return CsvLayout::plain;
  fail("--layout must be auto, llf or plain, got '{}'", name);
}

double duration_of(const Sequence& s) {
  if (s.frames() < 2) return 0.0;
  const double* t = s.time.data<double>();
  return t[s.frames() - 1] - t[0];
}

}  // namespace

void add_info_command(CLI::App& app, InfoArgs& args) {
  CLI::App* cmd = app.add_subcommand("info", "What a dataset holds (channels, rig, sequences, frames, splits, subjects), "
                                             "or with --cpu what this machine and build run");
  cmd->add_option("file,--in", args.path, "A mograd dataset (.h5), or a CSV take");
  cmd->add_flag("--cpu", args.cpu, "The CPU, the instruction sets this build uses, and each hot product's kernel path");
  cmd->add_flag("--json", args.json, "One JSON object per sequence, then one for the whole file");
  cmd->add_flag("--sequences", args.sequences, "Also list every sequence: id, subject, split, group, rate, length, tracks");
  cmd->add_flag("--stats", args.stats,
                "Corpus statistics: noisy-vs-clean MSE and what the smoothing baselines leave of it, blinks, channel ranges");
}

namespace {

void print_cpu(const CpuReport& r, bool json) {
  ResultRecord cpu;
  cpu.layout(0, 7).field("cpu", "cpu", r.model).field("arch", "build", r.arch, "-march=" + r.arch).layout(2, 11);
  for (const CpuFeature& f : r.features)
    cpu.field(f.name, f.name, f.present ? (f.compiled ? "used" : "present") : "absent",
              f.present ? (f.compiled ? "used by this build" : "present, not used by this build") : "absent");
  cpu.layout(0, 7).note("kernels").layout(2, 27);
  for (const auto& [product, path] : r.kernels) cpu.field(product, product, path);
  cpu.print(json);
}

void print_stats(const CorpusStats& st, bool json) {
  // Each smoothing baseline's noisy-vs-clean MSE: {"stats": "smoothing", ...} lines, or a
  // table after the statistics.
  ResultTable smoothing("smoothing", "smoothing baselines on the noisy tracks (MSE against clean)",
                        {{"method", "method", -10}, {"mse", "MSE", 9}, {"", "removes", 9}});
  smoothing.id_key("stats");
  for (const SmoothingResult& r : st.smoothing)
    smoothing.add({r.method, r.mse, fmt::format("{:.0f} %", 100.0 * (1.0 - r.mse / st.noisy_mse))});
  const auto percent = [](double share) { return fmt::format("{:.0f} %", 100.0 * share); };
  ResultRecord stats("statistics");
  stats.layout(2, 26).field("stats", "", "corpus").field("minutes", "", st.minutes);
  if (st.noisy_sequences == 0) {
    stats.note("no noisy tracks: nothing to compare");
  } else {
    stats.field("noisy_mse", "MSE noisy vs clean", st.noisy_mse, fmt::format("{:.5f} ({} sequences)", st.noisy_mse, st.noisy_sequences))
        .field("best_smoothing", "best smoothing", st.best.method,
               fmt::format("{} removes {} of the noisy error", st.best.method, percent(1.0 - st.best.mse / st.noisy_mse)))
        .field("best_smoothing_mse", "", st.best.mse);
  }
  stats.field("blinks_per_minute", "blinks", st.blinks_per_minute,
              fmt::format("{:.1f} a minute, peak eyeBlinkLeft {:.2f} clean, {:.2f} noisy", st.blinks_per_minute,
                          st.blink_depth_clean, st.blink_depth_noisy))
      .field("blink_depth_clean", "", st.blink_depth_clean)
      .field("blink_depth_noisy", "", st.blink_depth_noisy)
      .field("bilabial_runs", "", static_cast<long long>(st.bilabial_runs))
      .field("bilabial_closure_clean", "", st.bilabial_closure_clean)
      .field("bilabial_closure_noisy", "", st.bilabial_closure_noisy);
  if (st.bilabial_runs)
    stats.field("", "bilabials (M, B, P)", {},
                fmt::format("lips meet in {} of {} runs clean, {} noisy", percent(st.bilabial_closure_clean), st.bilabial_runs,
                            percent(st.bilabial_closure_noisy)));
  stats.note("channel ranges (clean)").layout(4, 20);
  for (std::size_t c = 0; c < st.channels.size(); ++c)
    stats.field("", st.channels[c], {}, fmt::format("[{:.3f}, {:.3f}]", st.channel_min[c], st.channel_max[c]));
  stats.print(json);
  if (json || st.noisy_sequences) smoothing.print(json);
}

}  // namespace

void add_import_command(CLI::App& app, ImportArgs& args) {
  CLI::App* cmd = app.add_subcommand("import", "Import a Live Link Face / ARKit CSV or a plain CSV (a time column plus channels)");
  cmd->add_option("--in,--csv", args.csv, "The CSV file (Live Link Face or plain)")->required();
  cmd->add_option("--out", args.out, "The dataset to write (.h5)")->check(in_existing_directory())->required();
  cmd->add_option("--layout", args.layout, "auto (default), llf or plain");
  cmd->add_option("--fps", args.fps, "Frame rate of the take (default: from the timecodes, or estimated)")
      ->check(positive_number());
  cmd->add_option("--id", args.id, "Sequence id (default: the CSV's file name)");
  cmd->add_option("--subject", args.subject, "Subject attribute");
  cmd->add_option("--split", args.split, "train (default), val or test");
  cmd->add_option("--group", args.group, "Group attribute (free-form)");
  cmd->add_flag("--as-noisy", args.as_noisy, "Store the curves as the noisy track too (tracker output to be cleaned)");
  refuse_outputs_over_inputs(cmd, {{"--out"}}, {"--in"});
}

void add_export_command(CLI::App& app, ExportArgs& args) {
  CLI::App* cmd = app.add_subcommand("export", "Write one sequence of a dataset as CSV");
  cmd->add_option("--in", args.in, "A dataset (.h5), or a CSV to write in another layout")->required();
  cmd->add_option("--seq", args.seq, "Sequence id (see mograd info --sequences), when the dataset holds several");
  cmd->add_option("--out", args.out, "The CSV file to write")->check(in_existing_directory())->required();
  cmd->add_option("--layout", args.layout, "plain (default) or llf (Live Link Face)");
  cmd->add_flag("--noisy", args.noisy, "Write the noisy track instead of the clean one");
  refuse_outputs_over_inputs(cmd, {{"--out"}}, {"--in"});
}

int run_info(const InfoArgs& args) {
  if (args.cpu) {
    print_cpu(cpu_report(), args.json);
    if (args.path.empty()) return 0;
  }
  if (args.path.empty()) fail("[info] expected a dataset file (or --cpu)");
  Dataset ds = read_dataset_or_csv(args.path);
  std::int64_t frames = 0;
  double seconds = 0.0;
  std::map<std::string, int> splits;
  std::set<std::string> subjects, rates;
  int with_noisy = 0, with_visemes = 0;
  ResultTable listed("sequences", "sequences",
                     {{"sequence", "id", -24}, {"subject", "subject", -12}, {"split", "split", -6}, {"group", "group", -12},
                      {"fps", "fps", 5, -4}, {"frames", "frames", 7}, {"seconds", "seconds", 8, 1}, {"noisy", "noisy", 6},
                      {"visemes", "visemes", 8}});
  listed.id_key("");
  for (const Sequence& s : ds.sequences) {
    frames += s.frames();
    seconds += duration_of(s);
    ++splits[s.split];
    subjects.insert(s.subject);
    rates.insert(fmt::format("{:g}", s.fps));
    with_noisy += s.noisy.defined();
    with_visemes += !s.visemes.empty();
    listed.add({s.id, s.subject, s.split, s.group, s.fps, static_cast<long long>(s.frames()), duration_of(s),
                s.noisy.defined(), !s.visemes.empty()});
  }
  const std::size_t shown = std::min<std::size_t>(4, ds.channels.size());
  std::vector<std::string> split_counts;
  for (const auto& [name, n] : splits) split_counts.push_back(fmt::format("{} {}", name.empty() ? "(none)" : name, n));
  ResultRecord summary(args.path);
  summary.field("file", "", args.path)
      .field("channels", "channels", static_cast<long long>(ds.channels.size()),
             fmt::format("{} ({}{})", ds.channels.size(), fmt::join(ds.channels.begin(), ds.channels.begin() + shown, ", "),
                         ds.channels.size() > shown ? ", ..." : ""))
      .field("rig", "rig", ds.rig.has_value(),
             ds.rig ? fmt::format("{} landmarks, {} distances", ds.rig->neutral.shape()[0], ds.rig->distances.size())
                    : "none (distance-based losses and controls need one)")
      .field("sequences", "sequences", static_cast<long long>(ds.sequences.size()),
             fmt::format("{} ({} with a noisy track, {} with visemes)", ds.sequences.size(), with_noisy, with_visemes))
      .field("frames", "frames", static_cast<long long>(frames), fmt::format("{} ({:.1f} minutes)", frames, seconds / 60.0))
      .field("seconds", "", seconds)
      .field("", "fps", {}, fmt::format("{}", fmt::join(rates, ", ")))
      .field("", "splits", {}, fmt::format("{}", fmt::join(split_counts, ", ")))
      .field("subjects", "subjects", static_cast<long long>(subjects.size()));
  summary.print(args.json);
  // Scripts find a sequence's id in the JSON lines, so they list every sequence.
  if (args.json || args.sequences) listed.print(args.json);
  if (args.stats) print_stats(corpus_stats(ds), args.json);
  return 0;
}

int run_import(const ImportArgs& args) {
  CsvImportOptions opts;
  opts.layout = parse_layout(args.layout);
  opts.fps = args.fps;
  CsvImportResult r;
  Dataset ds = csv_as_dataset(args.csv, opts, &r);
  if (!r.unknown_columns.empty())
    fmt::print(stderr, "mograd: note: {} columns are not rig channels and were skipped: {}\n", r.unknown_columns.size(),
               fmt::join(r.unknown_columns, ", "));
  if (!r.missing_channels.empty())
    fmt::print(stderr, "mograd: note: {} rig channels are not in the file and were set to 0: {}\n", r.missing_channels.size(),
               fmt::join(r.missing_channels, ", "));
  if (r.fps_source == "default")
    fmt::print(stderr, "mograd: note: the take never crosses a second, so its frame rate was assumed to be {:g}; pass --fps\n",
               r.sequence.fps);
  Sequence& s = ds.sequences[0];
  if (!args.id.empty()) s.id = args.id;
  s.subject = args.subject;
  s.split = args.split;
  s.group = args.group;
  if (args.as_noisy) s.noisy = s.clean.clone();
  write_dataset(args.out, ds);
  fmt::print("{}: sequence '{}', {} frames at {:g} fps\n", args.out, ds.sequences[0].id, ds.sequences[0].frames(), ds.sequences[0].fps);
  return 0;
}

int run_export(const ExportArgs& args) {
  const Dataset ds = read_dataset_or_csv(args.in);
  const Sequence* seq = &pick_sequence(ds, args.seq, args.in);
  CsvExportOptions opts;
  opts.layout = parse_layout(args.layout);
  if (opts.layout == CsvLayout::automatic) fail("--layout must be plain or llf for export");
  opts.noisy = args.noisy;
  CsvExportResult r = export_csv(args.out, *seq, ds.channels, opts);
  if (!r.unwritten_channels.empty())
    fmt::print(stderr, "mograd: note: channels not in the Live Link Face layout were not written: {}\n",
               fmt::join(r.unwritten_channels, ", "));
  fmt::print("{}: {} frames\n", args.out, seq->frames());
  return 0;
}

}  // namespace mograd
