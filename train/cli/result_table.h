#pragma once
// A command's result as one set of rows, printed from the same cells as JSON lines
// (`--json`: {"table": id, key: value, ...}, the form scripts and the report read, see
// train/report/json_rows.h) or as a text table for people. A table is declared once: each
// column says what it is called in JSON, what it is headed in text, and how it is shown there,
// so the two renderings cannot drift apart.
#include <string>
#include <variant>
#include <vector>

namespace mograd {

class JsonLine;

class ResultTable {
 public:
  // Not in this row (a mean row's or a summary row's column): left out of its JSON line, blank
  // in text.
  struct Absent {};
  // A cell: nothing (JSON null, text "-"), a number (non-finite: null and "-"), an integer,
  // a text, a yes/no, or absent.
  using Cell = std::variant<std::monostate, double, long long, std::string, bool, Absent>;
  struct Column {
    std::string key;     // the JSON field; empty: shown in text only
    std::string header;  // the text heading; empty: in JSON only
    int width = 9;       // text width; negative: left-aligned (a row's name)
    int digits = 5;      // decimals of a number in text; negative: significant digits ({:g})
  };

  ResultTable(std::string id, std::string title, std::vector<Column> columns);
  // One row, a cell per column in their order.
  void add(std::vector<Cell> cells);
  std::size_t rows() const { return rows_.size(); }
  // The JSON field that names the table in every line, "table" unless set; empty: no such
  // field (rows that are keyed by their first column, as `mograd bench --json`'s are).
  ResultTable& id_key(std::string key) {
    id_key_ = std::move(key);
    return *this;
  }

  // JSON lines, or the title after an empty line, the headings and a line per row.
  std::string render(bool json) const;
  void print(bool json) const;
  // The same in parts, for rows printed as they come (a sweep's, timed one by one): the
  // head (nothing in JSON), and row `r`.
  std::string render_head(bool json) const;
  std::string render_row(std::size_t r, bool json) const;

  // Lists the rows in text instead of tabulating them: no headings, each row one line,
  // `pattern` (fmt's "{}"s) filled with its headed cells in order, as the claims print
  // "  [holds] what: detail". JSON is unchanged.
  ResultTable& listed_as(std::string pattern) {
    listed_as_ = std::move(pattern);
    return *this;
  }

  // How a cell reads in text and is added to a JSON line (for ResultRecord too).
  static std::string text_of(const Cell& cell, int digits);
  static void add_to(JsonLine& line, const std::string& key, const Cell& cell);

 private:
  std::string id_, title_, id_key_ = "table", listed_as_;
  std::vector<Column> columns_;
  std::vector<std::vector<Cell>> rows_;
};

}  // namespace mograd
