#include "train/cli/plot_command.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fmt/format.h>

#include "tensor/error.h"
#include "train/cli/output_path.h"
#include "train/cli/take_io.h"
#include "train/data/dataset_io.h"
#include "train/report/training_curves.h"

namespace mograd {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

std::vector<std::size_t> parse_channels(const std::string& list, const std::vector<std::string>& available,
                                        const std::string& where) {
  std::vector<std::size_t> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string name = trim(list.substr(start, comma - start));
    start = comma + 1;
    if (name.empty()) continue;
    std::size_t found = available.size();
    for (std::size_t c = 0; c < available.size(); ++c)
      if (available[c] == name) found = c;  // an exact match wins over a case-insensitive one
    if (found == available.size())
      for (std::size_t c = 0; c < available.size(); ++c)
        if (lower(available[c]) == lower(name)) {
          found = c;
          break;
        }
    if (found == available.size())
      fail("{}: no channel '{}'; the channels are: {}", where, name, fmt::join(available, ", "));
    out.push_back(found);
  }
  if (out.empty()) fail("--channels is empty; the channels of {} are: {}", where, fmt::join(available, ", "));
  return out;
}


std::vector<double> column(const Tensor& t, std::int64_t frames, std::size_t channels, std::size_t c) {
  std::vector<double> v(static_cast<std::size_t>(frames));
  const float* p = t.data<float>();
  for (std::int64_t i = 0; i < frames; ++i) v[static_cast<std::size_t>(i)] = p[static_cast<std::size_t>(i) * channels + c];
  return v;
}

// Runs of equal viseme classes, as bands from the time of their first frame to the next run's.
std::vector<svg::Band> viseme_bands(const Sequence& s, const std::vector<double>& time) {
  std::vector<svg::Band> bands;
  const std::size_t n = std::min(s.visemes.size(), time.size());
  const double last = n >= 2 ? time[n - 1] + (time[n - 1] - time[n - 2]) : (n == 1 ? time[0] + 1.0 / std::max(1.0, s.fps) : 0.0);
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && s.visemes[j] == s.visemes[i]) ++j;
    svg::Band b;
    b.x0 = time[i];
    b.x1 = j < n ? time[j] : last;
    b.label = fmt::format("{}", static_cast<int>(s.visemes[i]));
    b.shade = static_cast<int>(bands.size() % 2);
    bands.push_back(b);
    i = j;
  }
  return bands;
}

}  // namespace

svg::Figure sequence_figure(const Dataset& ds, const std::string& seq_id, const std::string& channels,
                            const std::string& where) {
  const Sequence& s = pick_sequence(ds, seq_id, where);
  const std::vector<std::size_t> picked = parse_channels(channels, ds.channels, where);
  const std::int64_t frames = s.frames();
  const std::size_t nc = ds.channels.size();
  std::vector<double> time(static_cast<std::size_t>(frames));
  if (s.time.defined() && s.time.numel() == frames) {
    const double* t = s.time.data<double>();
    std::copy(t, t + frames, time.begin());
  } else {
    for (std::int64_t i = 0; i < frames; ++i) time[static_cast<std::size_t>(i)] = s.fps > 0 ? static_cast<double>(i) / s.fps : static_cast<double>(i);
  }
  const std::vector<svg::Band> bands = s.visemes.empty() ? std::vector<svg::Band>{} : viseme_bands(s, time);

  svg::Figure fig;
  std::string info = s.subject.empty() ? "" : "subject " + s.subject;
  if (!s.split.empty()) info += (info.empty() ? "" : ", ") + s.split;
  fig.title = fmt::format("{}: {}{}", std::filesystem::path(where).filename().string(), s.id, info.empty() ? "" : " (" + info + ")");
  fig.panel_height = !bands.empty() ? 200.0 : 190.0;
  for (std::size_t k = 0; k < picked.size(); ++k) {
    const std::size_t c = picked[k];
    svg::Panel& p = fig.panels.emplace_back();
    p.title = ds.channels[c];
    p.y_label = "weight";
    if (k + 1 == picked.size()) p.x_label = "time (s)";
    if (frames > 0) {
      p.series.push_back({"clean", time, column(s.clean, frames, nc, c), svg::LineStyle::solid, 0, 1.6});
      if (s.noisy.defined()) p.series.push_back({"noisy", time, column(s.noisy, frames, nc, c), svg::LineStyle::dashed, 1, 1.2});
    }
    if (!bands.empty()) {
      p.bands = bands;
      if (k == 0) p.title += "  (strip: viseme class)";
    }
  }
  return fig;
}

std::string default_log_svg(const std::string& log_csv) {
  const std::string stem = log_csv.ends_with(".csv") ? log_csv.substr(0, log_csv.size() - 4) : log_csv;
  return stem + ".svg";
}

void add_plot_command(CLI::App& app, PlotArgs& args) {
  CLI::App* cmd = app.add_subcommand(
      "plot", "Draw a sequence's curves over time (clean and noisy tracks), or a training log's metrics, as an SVG");
  CLI::Option* file = cmd->add_option("file,--in", args.file, "A mograd dataset (.h5), or a CSV take");
  cmd->add_option("--seq", args.seq, "Sequence id (see mograd info --sequences), when the dataset holds several")->needs(file);
  cmd->add_option("--channels", args.channels, "Comma-separated channel names, matched case-insensitively (e.g. jawOpen,mouthClose)")
      ->needs(file);
  cmd->add_option("--log", args.log, "A training's per-epoch log (<model>.log.csv) instead: every metric against the epoch")
      ->excludes(file);
  cmd->add_option("--out", args.out, "The SVG file to write (with --log, default: beside the log, <model>.log.svg)")->check(in_existing_directory());
  refuse_outputs_over_inputs(cmd, {{"--out"}}, {"file", "--log"});
  // What to draw is a usage error when it is missing, found while parsing as CLI11's own are.
  cmd->parse_complete_callback([&args] {
    if (args.log.empty() && args.file.empty())
      throw CLI::ValidationError("give a take (mograd plot --in F.h5 --channels a,b --out F.svg) or --log M.log.csv");
    if (args.log.empty() && (args.channels.empty() || args.out.empty()))
      throw CLI::ValidationError(fmt::format("--channels and --out are required with a take ({})", args.file));
  });
}

namespace {

int plot_log(const PlotArgs& args) {
  const std::string out = args.out.empty() ? default_log_svg(args.log) : args.out;
  const report::TrainingLog log = report::read_training_log(args.log);
  const svg::Figure fig = report::training_curve_figure(log, std::filesystem::path(args.log).filename().string());
  svg::write_svg_file(out, svg::render_svg(fig));
  fmt::print("{}: {} metrics over {} epochs\n", out, fig.panels.size(), log.columns[0].size());
  return 0;
}

}  // namespace

int run_plot(const PlotArgs& args) {
  if (!args.log.empty()) return plot_log(args);
  const Dataset ds = read_dataset_or_csv(args.file);
  const svg::Figure fig = sequence_figure(ds, args.seq, args.channels, args.file);
  svg::write_svg_file(args.out, svg::render_svg(fig));
  fmt::print("{}: {} panels, {} frames\n", args.out, fig.panels.size(), pick_sequence(ds, args.seq, args.file).frames());
  return 0;
}

}  // namespace mograd
