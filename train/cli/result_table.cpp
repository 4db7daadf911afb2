#include "train/cli/result_table.h"

#include <cmath>
#include <fmt/args.h>
#include <fmt/format.h>

#include "tensor/error.h"
#include "train/cli/json.h"
#include "train/eval/thesis_claim.h"

namespace mograd {
namespace {

std::string padded(const std::string& text, int width) {
  return width < 0 ? fmt::format("{:<{}}", text, -width) : fmt::format("{:>{}}", text, width);
}

}  // namespace

std::string ResultTable::text_of(const Cell& cell, int digits) {
  if (const double* v = std::get_if<double>(&cell)) {
    if (digits >= 0) return format_number(*v, digits);
    return std::isfinite(*v) ? fmt::format("{:.{}g}", *v, -digits) : "-";
  }
  if (const long long* v = std::get_if<long long>(&cell)) return std::to_string(*v);
  if (const std::string* v = std::get_if<std::string>(&cell)) return *v;
  if (const bool* v = std::get_if<bool>(&cell)) return *v ? "yes" : "no";
  if (std::holds_alternative<Absent>(cell)) return "";
  return "-";
}

void ResultTable::add_to(JsonLine& line, const std::string& key, const Cell& cell) {
  if (const double* v = std::get_if<double>(&cell)) line.field(key, *v);
  else if (const long long* v = std::get_if<long long>(&cell)) line.field(key, *v);
  else if (const std::string* v = std::get_if<std::string>(&cell)) line.field(key, *v);
  else if (const bool* v = std::get_if<bool>(&cell)) line.field(key, *v);
  else if (std::holds_alternative<Absent>(cell)) return;
  else line.field(key, NAN);  // null
}

ResultTable::ResultTable(std::string id, std::string title, std::vector<Column> columns)
    : id_(std::move(id)), title_(std::move(title)), columns_(std::move(columns)) {}

void ResultTable::add(std::vector<Cell> cells) {
  if (cells.size() != columns_.size())
    fail("[table {}] a row of {} cells, the table has {} columns", id_, cells.size(), columns_.size());
  rows_.push_back(std::move(cells));
}

std::string ResultTable::render_head(bool json) const {
  if (json) return "";
  if (!listed_as_.empty()) return fmt::format("\n{}\n", title_);
  std::string heading = " ";
  for (const Column& c : columns_)
    if (!c.header.empty()) heading += fmt::format(" {}", padded(c.header, c.width));
  return fmt::format("\n{}\n{}\n", title_, heading);
}

std::string ResultTable::render_row(std::size_t r, bool json) const {
  const std::vector<Cell>& row = rows_.at(r);
  if (json) {
    JsonLine line;
    if (!id_key_.empty()) line.field(id_key_, id_);
    for (std::size_t c = 0; c < columns_.size(); ++c)
      if (!columns_[c].key.empty()) add_to(line, columns_[c].key, row[c]);
    return fmt::format("{}\n", line.str());
  }
  if (!listed_as_.empty()) {
    fmt::dynamic_format_arg_store<fmt::format_context> args;
    for (std::size_t c = 0; c < columns_.size(); ++c)
      if (!columns_[c].header.empty()) args.push_back(text_of(row[c], columns_[c].digits));
    return fmt::vformat(listed_as_, args) + "\n";
  }
  std::string line = " ";
  for (std::size_t c = 0; c < columns_.size(); ++c)
    if (!columns_[c].header.empty()) line += fmt::format(" {}", padded(text_of(row[c], columns_[c].digits), columns_[c].width));
  line.erase(line.find_last_not_of(' ') + 1);  // absent cells at the end leave no blanks
  return fmt::format("{}\n", line);
}

std::string ResultTable::render(bool json) const {
  std::string out = render_head(json);
  for (std::size_t r = 0; r < rows_.size(); ++r) out += render_row(r, json);
  return out;
}

void ResultTable::print(bool json) const { fmt::print("{}", render(json)); }

}  // namespace mograd
