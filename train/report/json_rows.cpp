#include "train/report/json_rows.h"

#include <cstdlib>
#include <sstream>

#include "tensor/error.h"

namespace mograd::report {
namespace {

class RowParser {
 public:
  RowParser(const std::string& line, const std::string& where) : s_(line), where_(where) {}

  JsonRow row() {
    JsonRow r;
    expect('{');
    skip_space();
    if (peek() == '}') return ++i_, r;
    for (;;) {
      skip_space();
      std::string key = string();
      skip_space();
      expect(':');
      skip_space();
      r.fields.emplace_back(std::move(key), value());
      skip_space();
      if (peek() == ',') { ++i_; continue; }
      expect('}');
      return r;
    }
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }
  [[noreturn]] void bad(const char* expected) const {
    fail("[repro] {}: expected {} at column {} of a JSON row", where_, expected, i_ + 1);
  }
  void expect(char c) {
    if (peek() != c) bad(std::string(1, c).c_str());
    ++i_;
  }
  std::string string() {
    expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        const char e = peek();
        ++i_;
        switch (e) {
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'u': {  // json_escape writes \u00XX for control characters only
            out += static_cast<char>(std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16));
            i_ += 4;
            break;
          }
          default: out += e;
        }
      } else {
        out += c;
      }
    }
    expect('"');
    return out;
  }
  JsonValue value() {
    JsonValue v;
    if (peek() == '"') {
      v.kind = JsonValue::Kind::text;
      v.text = string();
    } else if (s_.compare(i_, 4, "true") == 0 || s_.compare(i_, 5, "false") == 0) {
      v.kind = JsonValue::Kind::boolean;
      v.boolean = s_[i_] == 't';
      i_ += v.boolean ? 4 : 5;
    } else if (s_.compare(i_, 4, "null") == 0) {
      i_ += 4;
    } else {
      const char* begin = s_.c_str() + i_;
      char* end = nullptr;
      v.kind = JsonValue::Kind::number;
      v.number = std::strtod(begin, &end);
      if (end == begin) bad("a string, number, true, false or null");
      i_ += static_cast<std::size_t>(end - begin);
    }
    return v;
  }

  const std::string& s_;
  std::string where_;
  std::size_t i_ = 0;
};

}  // namespace

const JsonValue* JsonRow::find(const std::string& key) const {
  for (const auto& [k, v] : fields)
    if (k == key) return &v;
  return nullptr;
}

std::string JsonRow::text(const std::string& key) const {
  const JsonValue* v = find(key);
  return v && v->kind == JsonValue::Kind::text ? v->text : std::string();
}

std::optional<double> JsonRow::number(const std::string& key) const {
  const JsonValue* v = find(key);
  if (!v || v->kind != JsonValue::Kind::number) return std::nullopt;
  return v->number;
}

std::vector<JsonRow> parse_json_rows(const std::string& output, const std::string& source) {
  std::vector<JsonRow> rows;
  std::istringstream in(output);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n)
    if (!line.empty() && line[0] == '{') rows.push_back(RowParser(line, fmt::format("{}:{}", source, n)).row());
  return rows;
}

std::vector<JsonRow> rows_of(const std::vector<JsonRow>& rows, const std::string& table, const std::string& key,
                             const std::string& value) {
  std::vector<JsonRow> out;
  for (const JsonRow& r : rows)
    if (r.text("table") == table && (key.empty() || r.text(key) == value)) out.push_back(r);
  return out;
}

}  // namespace mograd::report
