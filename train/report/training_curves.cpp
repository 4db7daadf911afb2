#include "train/report/training_curves.h"

#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <sstream>

#include "tensor/error.h"

namespace mograd::report {
namespace {

std::vector<std::string> split_csv_line(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();  // a log edited on Windows
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();  // getline drops a last empty cell
  return cells;
}

bool bookkeeping(const std::string& column) { return column == "epoch" || column == "seconds" || column == "best"; }

}  // namespace

TrainingLog read_training_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot read the training log (no such file, or not readable)", path);
  std::string line;
  if (!std::getline(in, line)) fail("{}:1: empty, expected a header 'epoch,seconds,...' (a training's <model>.log.csv)", path);
  TrainingLog log;
  log.header = split_csv_line(line);
  if (log.header.size() < 2 || log.header[0] != "epoch")
    fail("{}:1: expected a header 'epoch,seconds,...' (a training's <model>.log.csv), got '{}'", path,
         line.substr(0, 80));
  log.columns.resize(log.header.size());
  for (int n = 2; std::getline(in, line); ++n) {
    const std::vector<std::string> cells = split_csv_line(line);
    if (cells.size() != log.header.size())
      fail("{}:{}: {} cells, expected {} as in the header ({})", path, n, cells.size(), log.header.size(),
           fmt::join(log.header, ","));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      // An empty metric cell is a metric without a value (TrainingRun writes no "nan"): a gap
      // in its curve. The epoch and the seconds always have one.
      const bool no_value = cells[c].empty() && c >= 2;
      char* end = nullptr;
      const double v = no_value ? NAN : std::strtod(cells[c].c_str(), &end);
      if (!no_value && (cells[c].empty() || *end != '\0'))
        fail("{}:{}: column {} ({}): '{}' is not a number", path, n, c + 1, log.header[c], cells[c].substr(0, 40));
      log.columns[c].push_back(v);
    }
  }
  if (log.columns[0].empty()) fail("{}: a header but no epoch rows (the training finished no epoch)", path);
  return log;
}

svg::Figure training_curve_figure(const TrainingLog& log, const std::string& title) {
  svg::Figure fig;
  fig.title = title;
  fig.panel_height = 150.0;
  for (std::size_t c = 0; c < log.header.size(); ++c) {
    if (bookkeeping(log.header[c])) continue;
    svg::Panel& p = fig.panels.emplace_back();
    p.y_label = log.header[c];
    const int colour = static_cast<int>(fig.panels.size()) - 1;  // one colour per metric
    p.series.push_back({log.header[c], log.columns[0], log.columns[c], svg::LineStyle::solid, colour});
  }
  if (!fig.panels.empty()) fig.panels.back().x_label = "epoch";
  return fig;
}

std::string training_curve_svg(const std::string& log_csv, const std::string& title) {
  return svg::render_svg(training_curve_figure(read_training_log(log_csv), title));
}

}  // namespace mograd::report
