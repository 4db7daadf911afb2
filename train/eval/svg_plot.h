#pragma once
// A small SVG line-plot library: a figure of one or more panels stacked vertically, each
// with its own axes (ticks at round numbers), labels, a legend and named series of (x, y)
// points. render_svg returns a standalone SVG document (no scripts, fonts or anything
// fetched from the network), usable as a file or inlined in an HTML report.
//
// Used by `mograd plot` (curves of a sequence) and meant for training curves and reports.
//   svg::Figure fig;
//   fig.title = "take 1";
//   svg::Panel& p = fig.panels.emplace_back();
//   p.y_label = "jawOpen";
//   p.series.push_back({"clean", t, y});                         // palette colour 0, solid
//   p.series.push_back({"noisy", t, y2, svg::LineStyle::dashed}); // palette colour 1
//   svg::write_svg_file("out.svg", svg::render_svg(fig));
//
// Non-finite points (NaN, ±inf) are left out: a series' polyline is broken at them. An
// empty series keeps its legend entry; a panel with no finite points gets a [0, 1] axis; a
// constant series gets an axis around its value. The output never contains NaN.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mograd::svg {

enum class LineStyle { solid, dashed, dotted };

struct Series {
  std::string name;             // legend text (series with an empty name have no entry)
  std::vector<double> x, y;     // same length
  LineStyle style = LineStyle::solid;
  int colour = -1;              // index into palette(); -1: the series' position in its panel
  double width = 1.5;           // stroke width, pixels
};

// A labelled interval of x drawn as a shaded strip along the top of the plot area
// (e.g. the viseme of each stretch of frames).
struct Band {
  double x0 = 0.0, x1 = 0.0;
  std::string label;
  int shade = 0;  // alternating shades: 0 or 1
};

struct Panel {
  std::string title;    // above the panel, left
  std::string x_label;  // under the x axis (empty: none)
  std::string y_label;  // rotated, left of the y axis
  std::vector<Series> series;
  std::vector<Band> bands;
  // Fixed axis limits. By default the x axis spans the data exactly (ticks inside it) and
  // the y axis extends to the round ticks around the data.
  std::optional<double> x_min, x_max, y_min, y_max;
};

struct Figure {
  std::string title;
  double width = 900.0;         // pixels
  double panel_height = 220.0;  // pixels per panel, header and tick labels included
  std::vector<Panel> panels;
};

// The fixed colour palette (CSS hex colours), used cyclically.
const std::vector<std::string>& palette();

// Tick positions at round numbers (1, 2 or 5 times a power of ten apart) covering [lo, hi]:
// the first is <= lo and the last >= hi, about `target` intervals. Degenerate ranges
// (lo == hi, non-finite, lo > hi) give a sensible range around the value (or [0, 1]).
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

// A tick label: just enough decimals for ticks `step` apart, "0" rather than "-0".
std::string format_tick(double value, double step);

// Text safe inside an XML element or attribute: & < > " ' escaped.
std::string escape_xml(std::string_view text);

// The whole figure as a standalone SVG document.
std::string render_svg(const Figure& figure);

// Writes `svg` to `path` atomically (a temporary file beside it, renamed over it);
// fails with a mograd::Error naming the file.
void write_svg_file(const std::string& path, const std::string& svg);

}  // namespace mograd::svg
