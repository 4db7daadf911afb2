#include "train/cli/bench_command.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fmt/format.h>
#include <map>
#include <vector>

#include "tensor/parallel.h"
#include "train/cli/bench_workloads.h"
#include "train/cli/output_path.h"
#include "train/cli/result_table.h"
#include "train/eval/svg_plot.h"
#include "train/loop/progress.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

// The layers whose width is their hidden size (conv1d's is its channels).
bool recurrent_layer(const std::string& what) { return what == "lstm" || what == "gru"; }
const char* width_name(const std::string& what) { return recurrent_layer(what) ? "hidden" : "channels"; }

// One size option and the values it sweeps.
struct Axis {
  const char* option;  // "--hidden"
  const char* name;    // the JSON field and table column: "hidden"
  std::vector<std::int64_t> values;
};

std::vector<Axis> axes_of(const BenchArgs& a) {
  return {{"--batch", "batch", a.batch},     {"--frames", "frames", a.frames},       {"--layers", "layers", a.layers},
          {"--hidden", "hidden", a.hidden}, {"--channels", "channels", a.channels}, {"--kernel", "kernel", a.kernel}};
}

// Every combination of the axes' values (an axis with no values contributes 0: the default).
std::vector<std::vector<std::int64_t>> combinations(const std::vector<Axis>& axes) {
  std::vector<std::vector<std::int64_t>> out{{}};
  for (const Axis& axis : axes) {
    std::vector<std::vector<std::int64_t>> next;
    const std::vector<std::int64_t> values = axis.values.empty() ? std::vector<std::int64_t>{0} : axis.values;
    for (const auto& prefix : out)
      for (std::int64_t v : values) {
        next.push_back(prefix);
        next.back().push_back(v);
      }
    out = std::move(next);
  }
  return out;
}

struct Timing {
  Workload w;
  double per_unit = 0, fps = 0, gflops = 0;  // at the median repeat
  double best_gflops = 0;                    // at the fastest: a peak is a ceiling, which load only lowers
};

Timing time_workload(const std::string& what, const WorkloadSize& size, int repeats, int warmup) {
  Generator gen(1);  // also the dropout generator of the models: it outlives every step timed here
  Timing t{make_workload(what, size, gen)};
  for (int i = 0; i < warmup; ++i) t.w.step();
  std::vector<double> seconds;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    t.w.step();
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  const double fastest = *std::min_element(seconds.begin(), seconds.end());
  std::nth_element(seconds.begin(), seconds.begin() + seconds.size() / 2, seconds.end());
  const double median = seconds[seconds.size() / 2];
  t.per_unit = median / t.w.units_per_step;  // stream: per frame
  t.fps = t.w.frames_per_step / median;
  t.gflops = t.w.flops / t.per_unit * 1e-9;
  t.best_gflops = t.w.flops / (fastest / t.w.units_per_step) * 1e-9;
  t.w.step = {};  // its closures may hold `gen`: what is returned is the workload's sizes and counts
  return t;
}

// The rows of a run: every JSON field a column, in the order scripts have always read
// (bench/compare_models.py by key); in text the swept axes, then the timings. `frames` and
// `batch` are headed only when swept; the other axes are text columns of their own (their JSON
// fields come after the timings) and JSON's by-workload fields are absent where they do not apply.
ResultTable bench_table(const std::string& what, const std::vector<Axis>& axes, int repeats) {
  auto swept = [&](const char* name) {
    for (const Axis& axis : axes)
      if (axis.name == std::string(name)) return axis.values.size() > 1;
    return false;
  };
  auto axis_header = [&](const char* name) { return swept(name) ? std::string(name) : std::string(); };
  std::vector<ResultTable::Column> columns{{"name", ""}, {"threads", ""}, {"batch", axis_header("batch"), 8},
                                          {"frames", axis_header("frames"), 8}};
  for (const char* name : {"layers", "hidden", "channels", "kernel"})
    if (swept(name)) columns.push_back({"", name, 8});
  const std::vector<ResultTable::Column> timings{{"median_s", ""},
                                                 {"", "median ms", 12},
                                                 {"frames_per_s", ""},
                                                 {"", "frames/s", 12},
                                                 {"params", ""},
                                                 {"flops", ""},
                                                 {"gflops_per_s", "GFLOP/s", 9, 1},
                                                 {width_name(what), ""},
                                                 {"kernel", ""},
                                                 {"peak_gflops_per_s", ""},
                                                 {"", "% peak", 7},
                                                 {"cell", ""},
                                                 {"layers", ""},
                                                 {"weights", ""}};
  columns.insert(columns.end(), timings.begin(), timings.end());
  ResultTable t("bench",
                fmt::format("mograd bench {}, {} thread{}, the median of {} repeats", what, num_threads(),
                            num_threads() == 1 ? "" : "s", repeats),
                std::move(columns));
  t.id_key("");  // a row is named by its workload ("name"), not by a table
  return t;
}

void add_bench_row(ResultTable& table, const std::string& what, const std::vector<Axis>& axes, const Timing& t,
                   WeightFormat weights, double peak) {
  const ResultTable::Cell absent = ResultTable::Absent{};
  auto count = [](std::int64_t v) { return static_cast<long long>(v); };
  std::vector<ResultTable::Cell> cells{what, static_cast<long long>(num_threads()), count(t.w.batch), count(t.w.frames)};
  for (const Axis& axis : axes) {
    const std::string name = axis.name;
    if (axis.values.size() <= 1 || name == "batch" || name == "frames") continue;
    cells.push_back(count(name == "layers" ? t.w.layers : name == "kernel" ? t.w.kernel : t.w.width));
  }
  const std::vector<ResultTable::Cell> timings{
      t.per_unit,
      fmt::format("{:.4g}", t.per_unit * 1e3),
      t.fps,
      format_rate(t.fps),
      count(t.w.params),
      t.w.flops,
      t.gflops,
      t.w.width > 0 ? ResultTable::Cell(count(t.w.width)) : absent,
      t.w.kernel > 0 ? ResultTable::Cell(count(t.w.kernel)) : absent,
      peak > 0 ? ResultTable::Cell(peak) : absent,
      peak > 0 ? ResultTable::Cell(fmt::format("{:.0f}%", 100 * t.gflops / peak)) : ResultTable::Cell(std::monostate{}),
      t.w.layers > 0 ? ResultTable::Cell(std::string(recurrent_cell_name(t.w.cell))) : absent,
      t.w.layers > 0 ? ResultTable::Cell(count(t.w.layers)) : absent,
      what == "stream" ? ResultTable::Cell(std::string(weight_format_name(weights))) : absent};
  cells.insert(cells.end(), timings.begin(), timings.end());
  table.add(std::move(cells));
}

// The one-line summary of a single run (no sweep).
std::string summary(const std::string& what, const Timing& t, WeightFormat weights, int repeats) {
  const bool per_frame = t.w.units_per_step > 1;
  const std::string shape = per_frame ? "one frame at batch 1" : fmt::format("batch {}, {} frames", t.w.batch, t.w.frames);
  std::string extra =
      t.w.layers > 0 ? fmt::format(", {} {} layer{}", t.w.layers, t.w.cell == RecurrentCellKind::gru ? "GRU" : "LSTM",
                                   t.w.layers == 1 ? "" : "s")
                     : "";
  if (t.w.width > 0) extra += fmt::format(", {} {}", width_name(what), t.w.width);
  if (t.w.kernel > 0) extra += fmt::format(", kernel {}", t.w.kernel);
  if (what == "stream") extra += fmt::format(", {} weights", weight_format_name(weights));
  return fmt::format("{}: {}{}, {} thread{}: median {:.4g} ms {} ({} frames/s, {:.1f} GFLOP/s) over {} repeats", what,
                     shape, extra, num_threads(), num_threads() == 1 ? "" : "s", t.per_unit * 1e3,
                     per_frame ? "per frame" : "per step", format_rate(t.fps), t.gflops, repeats);
}

// GFLOP/s against the axis swept with the most values, one series per combination of the
// others, and the GEMM peak as a dashed line.
void write_sweep_svg(const std::string& path, const std::string& what, const std::vector<Axis>& axes,
                     const std::vector<std::vector<std::int64_t>>& combos, const std::vector<Timing>& rows, double peak) {
  std::size_t x_axis = 0;
  for (std::size_t i = 0; i < axes.size(); ++i)
    if (axes[i].values.size() > axes[x_axis].values.size()) x_axis = i;
  std::map<std::string, svg::Series> series;  // by the other axes' values
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::string label;
    for (std::size_t i = 0; i < axes.size(); ++i)
      if (i != x_axis && axes[i].values.size() > 1) label += fmt::format("{}{} {}", label.empty() ? "" : ", ", axes[i].name, combos[r][i]);
    svg::Series& s = series[label];
    s.name = label.empty() ? what : label;
    s.x.push_back(static_cast<double>(combos[r][x_axis]));
    s.y.push_back(rows[r].gflops);
  }
  svg::Figure fig;
  fig.title = fmt::format("mograd bench {}: GFLOP/s at {} thread{}", what, num_threads(), num_threads() == 1 ? "" : "s");
  svg::Panel& panel = fig.panels.emplace_back();
  panel.x_label = axes[x_axis].name;
  panel.y_label = "GFLOP/s";
  panel.y_min = 0;
  for (auto& [label, s] : series) panel.series.push_back(std::move(s));
  if (peak > 0 && !panel.series.empty()) {
    const auto [lo, hi] = std::minmax_element(panel.series.front().x.begin(), panel.series.front().x.end());
    panel.series.push_back({"GEMM peak (1024³, same run)", {*lo, *hi}, {peak, peak}, svg::LineStyle::dashed});
  }
  svg::write_svg_file(path, svg::render_svg(fig));
}

}  // namespace

void add_bench_command(CLI::App& app, BenchArgs& a) {
  CLI::App* cmd = app.add_subcommand("bench", "Time one training step of a model (or a layer, an inference, a GEMM)");
  cmd->add_option("what", a.what,
                  "Training steps: cleaner, regressor, autoencoder, inpaint; layers: lstm, gru, conv1d; inference: stream, "
                  "edit-infer, inpaint-infer; the GEMM peak: gemm")
      ->required()
      ->check(CLI::IsMember(workload_names()));
  const auto sizes = [&](const char* name, std::vector<std::int64_t>& values, const char* help, CLI::Validator check) {
    cmd->add_option(name, values, std::string(help) + "; a list (1,32) sweeps")->delimiter(',')->check(check);
  };
  sizes("--batch", a.batch, "Batch size (default 32; regressor and autoencoder 128)", positive_number());
  sizes("--frames", a.frames,
        "Frames per window (default 64; inpaint 200; edit-infer 202, inpaint-infer 200: the take; gemm: the matrices' "
        "side, 1024)",
        integer_in(2, 100000));
  sizes("--layers", a.layers, "Recurrent layers of cleaner, stream, inpaint, inpaint-infer (default 2) and of lstm, gru (default 1)",
        integer_in(1, 64));
  cmd->add_option("--cell", a.cell, "The recurrent cell of cleaner, stream, inpaint, inpaint-infer: lstm (default) or gru")
      ->check(CLI::IsMember({"lstm", "gru"}));
  sizes("--hidden", a.hidden, "lstm, gru: input and hidden size (default 128)", integer_in(1, 8192));
  sizes("--channels", a.channels, "conv1d: input and output channels (default 128)", integer_in(1, 8192));
  sizes("--kernel", a.kernel, "conv1d: kernel size (default 3)", integer_in(1, 64));
  cmd->add_option("--threads", a.threads, "Worker threads (default: as `mograd --threads`, MOGRAD_THREADS, all cores)")
      ->check(integer_in(1, 1024));
  cmd->add_option("--repeats", a.repeats, "Timed repeats (default 20); the median is reported")->check(integer_in(1, 100000));
  cmd->add_option("--warmup", a.warmup, "Untimed repeats first (default 3)")->check(integer_in(0, 100000));
  cmd->add_flag("--bf16", a.bf16, "stream: bf16 weights (mograd clean --bf16)");
  cmd->add_flag("--peak", a.peak, "Also time the GEMM peak (1024³ through matmul) and give each row as a share of it");
  cmd->add_option("--svg", a.svg, "Draw GFLOP/s against the size swept most, beside the GEMM peak, into this SVG")
      ->check(in_existing_directory());
  cmd->add_flag("--json", a.json,
                "One JSON object per combination: name, threads, batch, frames, median_s, frames_per_s, params, flops, "
                "gflops_per_s, ...");
}

int run_bench(const BenchArgs& a) {
  if (a.threads > 0) set_num_threads(a.threads);
  const WeightFormat weights = a.bf16 ? WeightFormat::bf16 : WeightFormat::f32;
  const std::vector<Axis> axes = axes_of(a);
  const std::vector<std::vector<std::int64_t>> combos = combinations(axes);
  if (!a.hidden.empty() && !recurrent_layer(a.what))
    fail("[bench] --hidden applies to lstm and gru (conv1d takes --channels)");
  if (!a.channels.empty() && a.what != "conv1d") fail("[bench] --channels applies to conv1d (lstm and gru take --hidden)");
  const auto size_of = [&](const std::vector<std::int64_t>& c) {
    return WorkloadSize{.batch = c[0], .frames = c[1], .layers = c[2], .width = std::max(c[3], c[4]), .kernel = c[5],
                        .weights = weights, .cell = parse_recurrent_cell(a.cell)};
  };
  for (const auto& c : combos) resolve_workload_size(a.what, size_of(c));  // every size's error before any timing
  const bool sweep = combos.size() > 1;
  double peak = 0;
  if (sweep || a.peak || !a.svg.empty()) {
    peak = time_workload("gemm", {}, std::max(3, a.repeats / 4), 1).best_gflops;
    if (!a.json) fmt::print("GEMM peak, float32 1024³ through matmul, {} thread{}: {:.1f} GFLOP/s\n", num_threads(),
                            num_threads() == 1 ? "" : "s", peak);
  }
  // A sweep's rows (and every JSON row) are printed as they are timed.
  std::vector<Timing> rows;
  ResultTable table = bench_table(a.what, axes, a.repeats);
  const bool as_table = a.json || sweep;
  if (as_table) fmt::print("{}", table.render_head(a.json));
  for (const auto& c : combos) {
    rows.push_back(time_workload(a.what, size_of(c), a.repeats, a.warmup));
    const Timing& t = rows.back();
    add_bench_row(table, a.what, axes, t, weights, peak);
    if (as_table)
      fmt::print("{}", table.render_row(table.rows() - 1, a.json));
    else
      fmt::print("{}{}\n", summary(a.what, t, weights, a.repeats),
                 peak > 0 ? fmt::format(" = {:.0f}% of the GEMM peak", 100 * t.gflops / peak) : "");
    std::fflush(stdout);
  }
  if (!a.svg.empty()) {
    write_sweep_svg(a.svg, a.what, axes, combos, rows, peak);
    if (!a.json) fmt::print("wrote {}\n", a.svg);
  }
  return 0;
}

}  // namespace mograd
