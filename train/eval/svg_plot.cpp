#include "train/eval/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <system_error>
#include <unistd.h>

#include "tensor/error.h"
#include "train/io/text_file.h"

namespace mograd::svg {
namespace {

constexpr double kMarginLeft = 70.0, kMarginRight = 20.0;
constexpr double kFigureTitle = 30.0;  // height of the figure title row, when there is one
constexpr double kHeader = 24.0;       // panel title and legend row
constexpr double kTickLabels = 20.0;   // under the x axis
constexpr double kXLabel = 16.0;       // under the tick labels, when there is an x label
constexpr double kBandHeight = 14.0;
constexpr double kCharWidth = 6.6;     // rough width of a 11-12 px sans-serif character

// A coordinate as text: finite by construction, two decimals are plenty.
std::string num(double v) {
  if (!std::isfinite(v)) v = 0.0;
  std::string s = fmt::format("{:.2f}", v);
  if (s == "-0.00") return std::string("0.00");
  return s;
}

double nice_step(double raw) {
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  const double m = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return m * p;
}

struct Range {
  double lo = 0.0, hi = 0.0;
  bool any = false;
  void add(double v) {
    if (!std::isfinite(v)) return;
    if (!any) lo = hi = v, any = true;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

const char* dash_of(LineStyle s) {
  switch (s) {
    case LineStyle::dashed: return " stroke-dasharray=\"6 4\"";
    case LineStyle::dotted: return " stroke-dasharray=\"1.5 3\"";
    case LineStyle::solid: break;
  }
  return "";
}

const std::string& colour_of(const Series& s, std::size_t index) {
  const auto& p = palette();
  const std::size_t i = s.colour >= 0 ? static_cast<std::size_t>(s.colour) : index;
  return p[i % p.size()];
}

// Maps data to pixels for one panel.
struct Frame {
  double left, top, width, height;  // plot area, pixels
  double x0, x1, y0, y1;            // axis limits, data
  double px(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double py(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

// Axis limits and ticks from the data (or the fixed limits).
// tight: the axis spans the data exactly (ticks inside it), as time axes do; otherwise it
// extends to the round ticks around the data.
std::vector<double> axis(const Range& r, std::optional<double> fixed_lo, std::optional<double> fixed_hi, bool tight,
                         double& lo, double& hi) {
  double a = fixed_lo.value_or(r.any ? r.lo : 0.0), b = fixed_hi.value_or(r.any ? r.hi : 1.0);
  std::vector<double> ticks = nice_ticks(a, b);
  const bool fixed = fixed_lo && fixed_hi && std::isfinite(*fixed_lo) && std::isfinite(*fixed_hi) && *fixed_lo < *fixed_hi;
  const bool tight_ok = tight && std::isfinite(a) && std::isfinite(b) && b - a > 1e-9 * std::max(std::abs(a), std::abs(b));
  if (fixed || tight_ok) {
    lo = fixed ? *fixed_lo : std::min(a, b), hi = fixed ? *fixed_hi : std::max(a, b);
    std::erase_if(ticks, [&](double t) { return t < lo - 1e-9 * (hi - lo) || t > hi + 1e-9 * (hi - lo); });
  } else {
    lo = ticks.front(), hi = ticks.back();
  }
  return ticks;
}

// The x and y ranges of a panel's finite points; its bands widen x.
std::pair<Range, Range> data_ranges(const Panel& panel) {
  Range xr, yr;
  for (const Series& s : panel.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) xr.add(s.x[i]), yr.add(s.y[i]);
  }
  for (const Band& b : panel.bands) xr.add(b.x0), xr.add(b.x1);
  return {xr, yr};
}

// A panel's plot area (under its header, above its tick labels and x label) and its axes.
struct Axes {
  Frame f;
  std::vector<double> xt, yt;  // ticks
};

Axes panel_axes(const Panel& panel, double top, double figure_width, double panel_height) {
  const auto [xr, yr] = data_ranges(panel);
  Axes a{};
  Frame& f = a.f;
  f.left = kMarginLeft;
  f.top = top + kHeader;
  f.width = std::max(10.0, figure_width - kMarginLeft - kMarginRight);
  f.height = std::max(10.0, panel_height - kHeader - kTickLabels - (panel.x_label.empty() ? 0.0 : kXLabel));
  a.xt = axis(xr, panel.x_min, panel.x_max, true, f.x0, f.x1);
  a.yt = axis(yr, panel.y_min, panel.y_max, false, f.y0, f.y1);
  return a;
}

// The distance between ticks, which decides their labels' decimals.
double tick_step(const std::vector<double>& ticks) { return ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0; }

// The plot area, a grid line at each tick and the ticks' labels.
void render_grid(std::string& out, const Axes& a) {
  const Frame& f = a.f;
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#ffffff\" stroke=\"#888888\" stroke-width=\"1\"/>\n",
                     num(f.left), num(f.top), num(f.width), num(f.height));
  out += "<g class=\"ticks\" font-size=\"11\" fill=\"#333333\">\n";
  const double xstep = tick_step(a.xt), ystep = tick_step(a.yt);
  for (double t : a.xt) {
    const double x = f.px(t);
    out += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n", num(x),
                       num(f.top), num(f.top + f.height));
    out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", num(x), num(f.top + f.height + 14),
                       escape_xml(format_tick(t, xstep)));
  }
  for (double t : a.yt) {
    const double y = f.py(t);
    out += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#e4e4e4\" stroke-width=\"1\"/>\n", num(f.left),
                       num(y), num(f.left + f.width));
    out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\n", num(f.left - 5), num(y + 4),
                       escape_xml(format_tick(t, ystep)));
  }
  out += "</g>\n";
}

// A band: a strip along the top of the plot area, labelled where the label fits.
void render_band(std::string& out, const Band& b, const Frame& f) {
  if (!std::isfinite(b.x0) || !std::isfinite(b.x1)) return;
  const double a = std::clamp(f.px(std::min(b.x0, b.x1)), f.left, f.left + f.width);
  const double z = std::clamp(f.px(std::max(b.x0, b.x1)), f.left, f.left + f.width);
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>\n", num(a), num(f.top), num(z - a),
                     num(kBandHeight), b.shade % 2 ? "#d0d7e2" : "#e8ecf2");
  if (!b.label.empty() && (z - a) > kCharWidth * static_cast<double>(b.label.size()) * 0.85 + 2)
    out += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", num((a + z) / 2), num(f.top + 10.5),
                       escape_xml(b.label));
}

void render_bands(std::string& out, const std::vector<Band>& bands, const Frame& f) {
  if (bands.empty()) return;
  out += "<g class=\"bands\" font-size=\"10\" fill=\"#333333\">\n";
  for (const Band& b : bands) render_band(out, b, f);
  out += "</g>\n";
}

// A series as polylines broken at its non-finite points, clipped to the plot area by
// clamping (values outside fixed limits stay on the edge). `index` is its place in the panel.
void render_polylines(std::string& out, const Series& s, std::size_t index, const Frame& f) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  std::string points;
  auto flush = [&] {
    if (!points.empty())
      out += fmt::format("<polyline data-series=\"{}\" stroke=\"{}\" stroke-width=\"{}\"{} points=\"{}\"/>\n", escape_xml(s.name),
                         colour_of(s, index), num(s.width), dash_of(s.style), points);
    points.clear();
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
      flush();
      continue;
    }
    const double x = std::clamp(f.px(s.x[i]), f.left, f.left + f.width);
    const double y = std::clamp(f.py(s.y[i]), f.top, f.top + f.height);
    if (!points.empty()) points += ' ';
    points += num(x) + ',' + num(y);
  }
  flush();
}

void render_series(std::string& out, const std::vector<Series>& series, const Frame& f) {
  out += "<g class=\"series\" fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\">\n";
  for (std::size_t si = 0; si < series.size(); ++si) render_polylines(out, series[si], si, f);
  out += "</g>\n";
}

// A series' legend entry at x (a line in its colour and style, then its name); returns
// where the next one starts.
double render_legend_entry(std::string& out, const Series& s, std::size_t index, double x, double top) {
  out += fmt::format("<line x1=\"{0}\" y1=\"{2}\" x2=\"{1}\" y2=\"{2}\" stroke=\"{3}\" stroke-width=\"{4}\"{5}/>\n", num(x), num(x + 22),
                     num(top + 12), colour_of(s, index), num(std::max(2.0, s.width)), dash_of(s.style));
  out += fmt::format("<text x=\"{}\" y=\"{}\">{}</text>\n", num(x + 27), num(top + 16), escape_xml(s.name));
  return x + 27 + kCharWidth * static_cast<double>(s.name.size()) + 16;
}

// The header row above the plot area: the panel's title, then the legend of its named series.
void render_header(std::string& out, const Panel& panel, double left, double top) {
  out += "<g class=\"legend\" font-size=\"12\" fill=\"#222222\">\n";
  double x = left;
  if (!panel.title.empty()) {
    out += fmt::format("<text x=\"{}\" y=\"{}\" font-weight=\"bold\">{}</text>\n", num(x), num(top + 16), escape_xml(panel.title));
    x += kCharWidth * 1.1 * static_cast<double>(panel.title.size()) + 18;
  }
  for (std::size_t si = 0; si < panel.series.size(); ++si)
    if (!panel.series[si].name.empty()) x = render_legend_entry(out, panel.series[si], si, x, top);
  out += "</g>\n";
}

void render_axis_labels(std::string& out, const Panel& panel, const Frame& f) {
  if (!panel.x_label.empty())
    out += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\" fill=\"#222222\">{}</text>\n",
                       num(f.left + f.width / 2), num(f.top + f.height + kTickLabels + 11), escape_xml(panel.x_label));
  if (!panel.y_label.empty()) {
    const double lx = 14, ly = f.top + f.height / 2;
    out += fmt::format(
        "<text x=\"{0}\" y=\"{1}\" font-size=\"12\" text-anchor=\"middle\" fill=\"#222222\" transform=\"rotate(-90 {0} {1})\">{2}</text>\n",
        num(lx), num(ly), escape_xml(panel.y_label));
  }
}

void render_panel(std::string& out, const Panel& panel, double top, double figure_width, double panel_height) {
  const Axes a = panel_axes(panel, top, figure_width, panel_height);
  out += "<g class=\"panel\">\n";
  render_grid(out, a);
  render_bands(out, panel.bands, a.f);
  render_series(out, panel.series, a.f);
  render_header(out, panel, a.f.left, top);
  render_axis_labels(out, panel, a.f);
  out += "</g>\n";
}

}  // namespace

const std::vector<std::string>& palette() {
  // Tableau 10: distinguishable, colour-blind friendlier than the CSS primaries.
  static const std::vector<std::string> p = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                             "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return p;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    if (std::isfinite(lo)) hi = lo;
    else if (std::isfinite(hi)) lo = hi;
    else lo = 0.0, hi = 1.0;
  }
  if (lo > hi) std::swap(lo, hi);
  const double mag = std::max(std::abs(lo), std::abs(hi));
  if (hi - lo <= mag * 1e-9 || hi - lo < std::numeric_limits<double>::min()) {  // constant
    const double pad = mag > 0 ? mag * 0.1 : 1.0;
    lo -= pad;
    hi += pad;
  }
  target = std::max(1, target);
  // step = mult * 10^e, and each tick is computed as an integer times mult, divided (or
  // multiplied) by an exact power of ten, so 0.6 comes out as 0.6 and not 0.6000000000000001.
  const double step = nice_step((hi - lo) / target);
  const int e = static_cast<int>(std::floor(std::log10(step) + 1e-9));
  const double mult = std::round(step / std::pow(10.0, e));
  const double scale = std::pow(10.0, std::abs(e));
  auto tick = [&](double k) {
    const double t = e < 0 ? (k * mult) / scale : (k * mult) * scale;
    return t == 0.0 ? 0.0 : t;  // no -0
  };
  double first = std::floor(lo / step + 1e-9), last = std::ceil(hi / step - 1e-9);
  while (tick(first) > lo) first -= 1.0;
  while (tick(last) < hi) last += 1.0;
  std::vector<double> ticks;
  for (double k = first; k <= last + 0.5; k += 1.0) ticks.push_back(tick(k));
  if (ticks.size() < 2) ticks.push_back(tick(last + 1.0));
  return ticks;
}

std::string format_tick(double value, double step) {
  if (!std::isfinite(value)) return "";
  if (!(step > 0) || !std::isfinite(step)) step = std::abs(value) > 0 ? std::abs(value) : 1.0;
  if (std::abs(value) < step * 1e-6) value = 0.0;
  const double mag = std::max(std::abs(value), step);
  if (mag >= 1e6 || step < 1e-4) return fmt::format("{:g}", value);
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  std::string s = fmt::format("{:.{}f}", value, decimals);
  if (s.find_first_not_of("-0.") == std::string::npos) return std::string("0");
  return s;
}

std::string escape_xml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        // control characters are not allowed in XML 1.0 (tab, newline, return are)
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') out += ' ';
        else out += c;
    }
  }
  return out;
}

std::string render_svg(const Figure& figure) {
  const double width = std::isfinite(figure.width) && figure.width > 100 ? figure.width : 900.0;
  const double ph = std::isfinite(figure.panel_height) && figure.panel_height > 60 ? figure.panel_height : 220.0;
  const double head = figure.title.empty() ? 6.0 : kFigureTitle;
  const double height = head + ph * static_cast<double>(figure.panels.size()) + 6.0;
  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"Helvetica, Arial, sans-serif\">\n",
      num(width), num(height));
  out += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>\n", num(width), num(height));
  if (!figure.title.empty())
    out += fmt::format("<text x=\"{}\" y=\"20\" font-size=\"15\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"#111111\">{}</text>\n",
                       num(width / 2), escape_xml(figure.title));
  for (std::size_t i = 0; i < figure.panels.size(); ++i)
    render_panel(out, figure.panels[i], head + ph * static_cast<double>(i), width, ph);
  out += "</svg>\n";
  return out;
}

void write_svg_file(const std::string& path, const std::string& svg) { write_text_atomically(path, svg); }

}  // namespace mograd::svg
