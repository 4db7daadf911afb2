#pragma once
// The rows `mograd eval … --json` prints (train/cli/json.h: one flat JSON object per line),
// read back for the report. Only flat objects of strings, numbers, booleans and null occur,
// so that is all this reads.
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mograd::report {

struct JsonValue {
  enum class Kind { null, number, text, boolean } kind = Kind::null;
  double number = 0.0;
  std::string text;
  bool boolean = false;
};

// The fields of one row, in the order they were written.
struct JsonRow {
  std::vector<std::pair<std::string, JsonValue>> fields;
  const JsonValue* find(const std::string& key) const;
  std::string text(const std::string& key) const;   // "" when absent or not a string
  std::optional<double> number(const std::string& key) const;
};

// Every line of `output` that starts with '{' (other lines — progress, file names — are
// skipped); a malformed row is an error naming `source` and the line number.
std::vector<JsonRow> parse_json_rows(const std::string& output, const std::string& source);

// The rows whose "table" is `table` (and, when `key` is not empty, whose `key` is `value`).
std::vector<JsonRow> rows_of(const std::vector<JsonRow>& rows, const std::string& table, const std::string& key = "",
                             const std::string& value = "");

}  // namespace mograd::report
