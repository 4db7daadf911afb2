#include "train/models/control_edits.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fstream>
#include <sstream>

#include "tensor/error.h"
#include "train/data/finite_frames.h"

namespace mograd {
namespace {

// The distances some group reads: only those are controls.
std::vector<std::int64_t> control_columns(const EditingLayout& layout) {
  std::vector<std::int64_t> out;
  for (const GroupLayout& g : layout.groups) out.insert(out.end(), g.controls.begin(), g.controls.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::string control_names(const EditingLayout& layout) {
  std::vector<std::string> names;
  for (std::int64_t d : control_columns(layout)) names.push_back(layout.distances[d]);
  return fmt::format("{}", fmt::join(names, ", "));
}

std::int64_t control_column(const std::string& name, const EditingLayout& layout) {
  const std::vector<std::int64_t> controls = control_columns(layout);
  for (std::int64_t d : controls)
    if (layout.distances[d] == name) return d;
  return -1;
}

// A cursor over one edit expression; errors give the column (1-based) in the whole text.
struct Cursor {
  std::string_view text;
  std::size_t pos, end;
  const std::string& edit;

  [[noreturn]] void error(const std::string& expected) const {
    fail("edit '{}' at column {}: expected {}{}", edit, pos + 1, expected,
         pos < end ? fmt::format(", found '{}'", text.substr(pos, end - pos)) : ", found the end");
  }
  void skip_space() {
    while (pos < end && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
  }
  bool take(char c) {
    skip_space();
    if (pos < end && text[pos] == c) return ++pos, true;
    return false;
  }
  std::string name() {
    skip_space();
    const std::size_t start = pos;
    while (pos < end && (std::isalnum(static_cast<unsigned char>(text[pos])) || text[pos] == '_')) ++pos;
    if (pos == start) error("a control name");
    return std::string(text.substr(start, pos - start));
  }
  template <class T> bool number(T& out) {
    skip_space();
    const char* first = text.data() + pos;
    if constexpr (std::is_floating_point_v<T>) {
      // from_chars does not take a leading '+'; a value is never signed here anyway
      const auto [ptr, ec] = std::from_chars(first, text.data() + end, out, std::chars_format::general);
      // from_chars reads "nan" and "inf": an edit by them would only poison the take.
      if (ec != std::errc() || !std::isfinite(out)) return false;
      pos = static_cast<std::size_t>(ptr - text.data());
    } else {
      const auto [ptr, ec] = std::from_chars(first, text.data() + end, out);
      if (ec != std::errc()) return false;
      pos = static_cast<std::size_t>(ptr - text.data());
    }
    return true;
  }
};

ControlEdit parse_one(std::string_view text, std::size_t start, std::size_t end, const EditingLayout& layout) {
  const std::string edit(text.substr(start, end - start));
  Cursor cur{text, start, end, edit};
  ControlEdit e;
  e.text = edit;
  const std::size_t name_at = (cur.skip_space(), cur.pos);
  const std::string target = cur.name();
  if (const std::int64_t d = control_column(target, layout); d >= 0) {
    e.distances.push_back(d);
  } else {
    const auto& aliases = control_aliases();
    const auto alias = std::find_if(aliases.begin(), aliases.end(), [&](const auto& a) { return a.first == target; });
    if (alias == aliases.end()) {
      std::vector<std::string> names;
      for (const auto& a : aliases) names.push_back(a.first);
      cur.pos = name_at;
      cur.error(fmt::format("a control ({}) or an alias ({})", control_names(layout), fmt::join(names, ", ")));
    }
    for (const std::string& n : alias->second)
      if (const std::int64_t d = control_column(n, layout); d >= 0) e.distances.push_back(d);
    if (e.distances.empty()) fail("edit '{}': the model has none of the controls '{}' stands for", edit, target);
  }
  cur.skip_space();
  if (cur.pos >= end || std::string_view("*+-=").find(text[cur.pos]) == std::string_view::npos) cur.error("'*', '+', '-' or '='");
  e.op = text[cur.pos++];
  if (!cur.number(e.value)) cur.error("a finite number");
  if (cur.take('@')) {
    if (!cur.number(e.first)) e.first = 0;
    if (!cur.take(':')) cur.error("':' between the first frame and the end of the range");
    if (!cur.number(e.end)) e.end = -1;
    if (e.first < 0) cur.error("a frame number >= 0");
    if (e.end != -1 && e.end <= e.first) fail("edit '{}': the range {}:{} is empty (the end is excluded)", edit, e.first, e.end);
  }
  cur.skip_space();
  if (cur.pos != end) cur.error("'@first:end', ';' or the end of the edit");
  return e;
}

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) {
    const auto b = cell.find_first_not_of(" \t\r"), e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace

const std::vector<std::pair<std::string, std::vector<std::string>>>& control_aliases() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> aliases{
      {"mouth_open", {"inner_lip_vertical"}},
      {"mouth_width", {"inner_lip_horizontal"}},
      {"mouth_corners", {"upper_lip_to_corner_left", "upper_lip_to_corner_right"}},
      {"eyelids", {"eyelid_left", "eyelid_right"}},
      {"lips_forward", {"nose_bridge_to_upper_lip", "chin_to_lower_lip"}},
      {"brows", {"brow_inner_left", "brow_outer_left", "brow_inner_right", "brow_outer_right"}},
  };
  return aliases;
}

std::vector<ControlEdit> parse_control_edits(std::string_view text, const EditingLayout& layout) {
  std::vector<ControlEdit> edits;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t end = std::min(text.find(';', start), text.size());
    if (text.substr(start, end - start).find_first_not_of(" \t") != std::string_view::npos)
      edits.push_back(parse_one(text, start, end, layout));
    start = end + 1;
  }
  if (edits.empty()) fail("no edit in '{}' (e.g. mouth_corners*1.3@40:120)", text);
  return edits;
}

void apply_control_edits(Tensor& distances, const std::vector<ControlEdit>& edits) {
  const std::int64_t T = distances.size(0), D = distances.size(1);
  float* d = distances.data<float>();
  for (const ControlEdit& e : edits) {
    const std::int64_t end = e.end < 0 ? T : e.end;
    if (e.first >= T || end > T)
      fail("edit '{}': frames {}:{} are outside the take's {} frames (0:{})", e.text, e.first, end, T, T);
    for (std::int64_t t = e.first; t < end; ++t)
      for (std::int64_t k : e.distances) {
        float& v = d[t * D + k];
        switch (e.op) {
          case '*': v = static_cast<float>(v * e.value); break;
          case '+': v = static_cast<float>(v + e.value); break;
          case '-': v = static_cast<float>(v - e.value); break;
          default: v = static_cast<float>(e.value); break;
        }
      }
  }
}

void apply_control_csv(Tensor& distances, const std::string& path, const EditingLayout& layout) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("{}: cannot read the controls CSV", path);
  std::stringstream text;
  text << in.rdbuf();
  apply_control_csv_text(distances, text.str(), path, layout);
}

void apply_control_csv_text(Tensor& distances, std::string_view text, const std::string& name, const EditingLayout& layout) {
  const std::int64_t T = distances.size(0), D = distances.size(1);
  std::stringstream lines{std::string(text)};
  std::string line;
  if (!std::getline(lines, line)) fail("{}: empty, expected a header of control names", name);
  const std::vector<std::string> header = split_cells(line);
  std::vector<std::int64_t> columns;  // per CSV column: the distance, or −1 for "frame"
  for (std::size_t j = 0; j < header.size(); ++j) {
    if (j == 0 && header[j] == "frame") {
      columns.push_back(-1);
      continue;
    }
    const std::int64_t d = control_column(header[j], layout);
    if (d < 0) fail("{}:1: column {} is '{}', expected a control ({})", name, j + 1, header[j], control_names(layout));
    if (std::find(columns.begin(), columns.end(), d) != columns.end()) fail("{}:1: control '{}' appears twice", name, header[j]);
    columns.push_back(d);
  }
  float* out = distances.data<float>();
  std::vector<float> values(static_cast<std::size_t>(T) * header.size());
  std::int64_t row = 0;
  for (std::int64_t number = 2; std::getline(lines, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (row == T) fail("{}:{}: more rows than the take's {} frames", name, number, T);
    const std::vector<std::string> cells = split_cells(line);
    if (cells.size() != header.size())
      fail("{}:{}: {} cells, expected {} (one per header column)", name, number, cells.size(), header.size());
    for (std::size_t j = 0; j < cells.size(); ++j) {
      double v = 0;
      const auto [ptr, ec] = std::from_chars(cells[j].data(), cells[j].data() + cells[j].size(), v);
      if (cells[j].empty() || ec != std::errc() || ptr != cells[j].data() + cells[j].size() || !std::isfinite(v))
        fail("{}:{}: column {} ('{}') is '{}', expected a number", name, number, j + 1, header[j], cells[j]);
      values[row * header.size() + j] = static_cast<float>(v);
    }
    ++row;
  }
  if (row != T) fail("{}: {} rows of controls, expected one per frame of the take ({})", name, row, T);
  for (std::int64_t t = 0; t < T; ++t)
    for (std::size_t j = 0; j < columns.size(); ++j)
      if (columns[j] >= 0) out[t * D + columns[j]] = values[t * header.size() + j];
}

std::string format_control_csv(const Tensor& distances, const EditingLayout& layout) {
  const std::int64_t T = distances.size(0), D = distances.size(1);
  const std::vector<std::int64_t> controls = control_columns(layout);
  std::vector<std::string> names;
  for (std::int64_t d : controls) names.push_back(layout.distances[d]);
  std::string text = "frame";
  for (const std::string& n : names) text += "," + n;
  text += '\n';
  const float* v = distances.data<float>();
  std::vector<float> row(controls.size());
  for (std::int64_t t = 0; t < T; ++t) {
    for (std::size_t c = 0; c < controls.size(); ++c) row[c] = v[t * D + controls[c]];
    if (const std::string bad = first_non_finite_in_frame(row, names, t); !bad.empty())
      fail("[edit] the control curves are not finite: {} (no controls CSV written)", bad);
    text += std::to_string(t);
    for (float x : row) text += fmt::format(",{}", x);
    text += '\n';
  }
  return text;
}

}  // namespace mograd
