#include "train/report/training_curves.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "tensor/error.h"
#include "train/eval/svg_plot.h"

namespace mograd::report {
namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  return cells;
}

}  // namespace

std::string training_curve_svg(const std::string& log_csv, const std::string& title) {
  std::ifstream in(log_csv);
  if (!in) fail("[repro] cannot read the training log {}", log_csv);
  std::string line;
  if (!std::getline(in, line)) fail("[repro] {}: empty, expected a header 'epoch,seconds,...'", log_csv);
  const std::vector<std::string> header = split_csv_line(line);
  if (header.size() < 3 || header[0] != "epoch") fail("[repro] {}: expected a header 'epoch,seconds,...'", log_csv);
  std::vector<std::vector<double>> columns(header.size());
  for (int n = 2; std::getline(in, line); ++n) {
    const std::vector<std::string> cells = split_csv_line(line);
    if (cells.size() != header.size())
      fail("[repro] {}:{}: {} cells, expected {} as in the header", log_csv, n, cells.size(), header.size());
    for (std::size_t c = 0; c < cells.size(); ++c) columns[c].push_back(std::strtod(cells[c].c_str(), nullptr));
  }
  svg::Figure fig;
  fig.title = title;
  svg::Panel& p = fig.panels.emplace_back();
  p.x_label = "epoch";
  p.y_label = "loss";
  // Every metric but the bookkeeping columns; each trainer names its own.
  for (std::size_t c = 1; c < header.size(); ++c)
    if (header[c] != "seconds" && header[c] != "best") p.series.push_back({header[c], columns[0], columns[c]});
  return svg::render_svg(fig);
}

}  // namespace mograd::report
