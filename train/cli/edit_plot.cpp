#include "train/cli/edit_plot.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "train/eval/channel_series.h"
#include "train/eval/svg_plot.h"
#include "train/models/take_edit.h"

namespace mograd {
namespace {

constexpr std::size_t kMostControls = 4, kMostChannels = 3;

// The runs of changed frames, as half-open [begin, end) — the edit grammar's @a:b.
std::vector<std::pair<std::int64_t, std::int64_t>> changed_runs(const std::vector<bool>& changed) {
  std::vector<std::pair<std::int64_t, std::int64_t>> runs;
  const auto T = static_cast<std::int64_t>(changed.size());
  for (std::int64_t t = 0; t < T;) {
    if (!changed[t]) {
      ++t;
      continue;
    }
    std::int64_t end = t;
    while (end < T && changed[end]) ++end;
    runs.emplace_back(t, end);
    t = end;
  }
  return runs;
}

// The columns of a and b [T, N] that differ most over frames [lo, hi], largest first, at
// most `most` of them and none that does not differ at all.
std::vector<std::int64_t> most_changed(const Tensor& a, const Tensor& b, std::int64_t lo, std::int64_t hi, std::size_t most) {
  const std::int64_t N = a.shape()[1];
  const float* x = a.data<float>();
  const float* y = b.data<float>();
  std::vector<std::pair<double, std::int64_t>> change;
  for (std::int64_t n = 0; n < N; ++n) {
    double largest = 0.0;
    for (std::int64_t t = lo; t <= hi; ++t) largest = std::max(largest, std::abs(static_cast<double>(y[t * N + n]) - x[t * N + n]));
    if (largest > 0.0) change.emplace_back(largest, n);
  }
  std::stable_sort(change.begin(), change.end(), [](const auto& p, const auto& q) { return p.first > q.first; });
  std::vector<std::int64_t> columns;
  for (std::size_t k = 0; k < std::min(most, change.size()); ++k) columns.push_back(change[k].second);
  return columns;
}

}  // namespace

void plot_edit(const std::string& path, const EditingLayout& layout, const EditPlot& plot) {
  const Tensor& before = *plot.before;
  const std::int64_t T = before.shape()[0];
  const Tensor measured_before = layout.measure(before), measured_after = layout.measure(*plot.after);
  const auto runs = changed_runs(changed_frames(measured_before, *plot.targets));
  // The edited frames with context either side, to see the blend into the take; no edit: the whole take.
  std::int64_t lo = 0, hi = T - 1;
  if (!runs.empty()) {
    const std::int64_t margin = std::max<std::int64_t>(25, (runs.back().second - runs.front().first) / 4);
    lo = std::max<std::int64_t>(0, runs.front().first - margin);
    hi = std::min<std::int64_t>(T - 1, runs.back().second - 1 + margin);
  }
  const std::vector<double> frames = frame_axis(lo, hi);
  std::vector<svg::Band> bands;
  for (const auto& [begin, end] : runs)
    bands.push_back({static_cast<double>(begin), static_cast<double>(end - 1), fmt::format("{}:{}", begin, end)});

  svg::Figure fig;
  fig.title = plot.title;
  auto add_panel = [&](const std::string& label) -> svg::Panel& {
    svg::Panel& p = fig.panels.emplace_back();
    p.y_label = label;
    p.x_label = "frame";
    p.bands = bands;
    return p;
  };
  for (const std::int64_t d : most_changed(measured_before, *plot.targets, lo, hi, kMostControls)) {
    svg::Panel& p = add_panel(layout.distances[d]);
    p.title = "control";
    p.series.push_back({"before", frames, channel_series(measured_before, d, lo, hi), svg::LineStyle::dotted, 0});
    p.series.push_back({"target", frames, channel_series(*plot.targets, d, lo, hi), svg::LineStyle::dashed, 1});
    p.series.push_back({"after (measured)", frames, channel_series(measured_after, d, lo, hi), svg::LineStyle::solid, 2});
  }
  for (const std::int64_t c : most_changed(before, *plot.after, lo, hi, kMostChannels)) {
    svg::Panel& p = add_panel(layout.channels[c]);
    p.title = "blendshape";
    p.series.push_back({"before", frames, channel_series(before, c, lo, hi), svg::LineStyle::dotted, 0});
    p.series.push_back({"after", frames, channel_series(*plot.after, c, lo, hi), svg::LineStyle::solid, 2});
  }
  if (fig.panels.empty()) {
    svg::Panel& p = add_panel(layout.channels.front());
    p.title = "no control or channel changed";
    p.series.push_back({"before = after", frames, channel_series(before, 0, lo, hi), svg::LineStyle::solid, 0});
  }
  svg::write_svg_file(path, svg::render_svg(fig));
}

}  // namespace mograd
