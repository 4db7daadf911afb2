#include "train/report/row_tables.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

namespace mograd::report {
namespace {

std::vector<std::string> column_order(const std::vector<JsonRow>& rows, const std::vector<std::string>& leave_out) {
  std::vector<std::string> keys;
  for (const JsonRow& r : rows)
    for (const auto& [k, v] : r.fields)
      if (k != "table" && std::find(leave_out.begin(), leave_out.end(), k) == leave_out.end() &&
          std::find(keys.begin(), keys.end(), k) == keys.end())
        keys.push_back(k);
  // thesis_X just before X
  std::vector<std::string> ordered;
  for (const std::string& k : keys) {
    if (k.starts_with("thesis_") && std::find(keys.begin(), keys.end(), k.substr(7)) != keys.end()) continue;
    const std::string thesis = "thesis_" + k;
    if (std::find(keys.begin(), keys.end(), thesis) != keys.end()) ordered.push_back(thesis);
    ordered.push_back(k);
  }
  return ordered;
}

std::string header_of(std::string key) {
  std::replace(key.begin(), key.end(), '_', ' ');
  if (key.starts_with("thesis ")) return "thesis: " + key.substr(7);
  return key;
}

}  // namespace

std::string format_cell(const JsonValue& v) {
  switch (v.kind) {
    case JsonValue::Kind::null: return "-";
    case JsonValue::Kind::text: return v.text;
    case JsonValue::Kind::boolean: return v.boolean ? "yes" : "no";
    case JsonValue::Kind::number:
      return std::isfinite(v.number) ? fmt::format("{:.5g}", v.number) : std::string("-");
  }
  return "-";
}

Table table_from_rows(const std::string& caption, const std::vector<JsonRow>& rows,
                      const std::vector<std::string>& leave_out) {
  Table t;
  t.caption = caption;
  const std::vector<std::string> keys = column_order(rows, leave_out);
  for (const std::string& k : keys) t.header.push_back(header_of(k));
  for (const JsonRow& r : rows) {
    std::vector<std::string>& cells = t.rows.emplace_back();
    for (const std::string& k : keys) {
      const JsonValue* v = r.find(k);
      cells.push_back(v ? format_cell(*v) : "");
    }
  }
  return t;
}

std::vector<Claim> claims_from_rows(const std::vector<JsonRow>& rows, const std::string& prefix) {
  std::vector<Claim> claims;
  for (const JsonRow& r : rows_of(rows, "claims")) {
    const JsonValue* holds = r.find("holds");
    const bool held = holds && holds->kind == JsonValue::Kind::boolean && holds->boolean;
    claims.push_back({prefix + r.text("method"), r.text("detail"), held});
  }
  return claims;
}

}  // namespace mograd::report
