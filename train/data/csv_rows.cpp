#include "train/data/csv_rows.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <system_error>

#include <fmt/format.h>

#include "tensor/error.h"

namespace mograd {

// ---- text helpers -----------------------------------------------------------------------

std::string csv_lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string csv_shown(std::string_view s) {
  if (s.size() > 40) return fmt::format("'{}...'", s.substr(0, 40));
  return fmt::format("'{}'", s);
}

std::string csv_join(const std::vector<std::string>& v, std::size_t limit) {
  std::string out;
  for (std::size_t i = 0; i < v.size() && i < limit; ++i) out += (i ? ", " : "") + v[i];
  if (v.size() > limit) out += fmt::format(", ... ({} in all)", v.size());
  return out;
}

std::vector<std::string> check_csv_channels(const std::vector<std::string>& channels, const std::string& what) {
  if (channels.empty()) fail("[csv] {}: the channel list is empty", what);
  std::map<std::string, std::string> seen;
  std::vector<std::string> low;
  for (const auto& c : channels) {
    if (c.empty()) fail("[csv] {}: the channel list holds an empty name", what);
    std::string l = csv_lower(c);
    auto [it, fresh] = seen.emplace(l, c);
    if (!fresh) fail("[csv] {}: channels '{}' and '{}' differ only in case", what, it->second, c);
    low.push_back(std::move(l));
  }
  return low;
}

namespace {

template <class F> void append_shortest_value(std::string& out, F v) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ptr);
}

}  // namespace

void append_shortest(std::string& out, float v) { append_shortest_value(out, v); }
void append_shortest(std::string& out, double v) { append_shortest_value(out, v); }

// ---- lines ------------------------------------------------------------------------------

CsvLineReader::CsvLineReader(std::streambuf* buf, std::string name, std::size_t max)
    : buf_(buf), name_(std::move(name)), max_(max) {}

bool CsvLineReader::next(std::string& out) {
  out.clear();
  int c = buf_->sbumpc();
  if (c == std::char_traits<char>::eof()) return false;
  ++line_;
  while (c != std::char_traits<char>::eof() && c != '\n') {
    if (out.size() >= max_) fail("[csv] {}:{}: line is longer than {} bytes (is this a CSV file?)", name_, line_, max_);
    if (c == 0) fail("[csv] {}:{}: contains a NUL byte (is this a CSV file?)", name_, line_);
    out.push_back(static_cast<char>(c));
    c = buf_->sbumpc();
  }
  if (!out.empty() && out.back() == '\r') out.pop_back();
  if (line_ == 1 && out.starts_with("\xEF\xBB\xBF")) out.erase(0, 3);
  return true;
}

bool blank_csv_line(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t'; });
}

namespace {

std::string_view trim(std::string_view s, char delim) {
  auto ws = [delim](char c) { return (c == ' ' || c == '\t') && c != delim; };
  while (!s.empty() && ws(s.front())) s.remove_prefix(1);
  while (!s.empty() && ws(s.back())) s.remove_suffix(1);
  return s;
}

// Splits one line into cells (RFC 4180 quotes within the line; no embedded newlines), and,
// when `spans` is given, where each cell lies in the line.
void split(std::string_view line, char delim, const std::string& name, std::int64_t lineno,
           std::vector<std::string>& cells, std::vector<std::pair<std::size_t, std::size_t>>* spans = nullptr) {
  cells.clear();
  if (spans) spans->clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (true) {
    std::size_t j = i;
    std::size_t end;  // where the cell's text ends: its delimiter or the end of the line
    while (j < n && (line[j] == ' ' || line[j] == '\t') && line[j] != delim) ++j;
    if (j < n && line[j] == '"') {
      std::string cell;
      std::size_t k = j + 1;
      bool closed = false;
      while (k < n) {
        if (line[k] == '"') {
          if (k + 1 < n && line[k + 1] == '"') {
            cell.push_back('"');
            k += 2;
            continue;
          }
          closed = true;
          ++k;
          break;
        }
        cell.push_back(line[k++]);
      }
      if (!closed) fail("[csv] {}:{}: column {}: a quoted cell has no closing quote", name, lineno, cells.size() + 1);
      while (k < n && line[k] != delim) {
        if (line[k] != ' ' && line[k] != '\t')
          fail("[csv] {}:{}: column {}: expected '{}' after the closing quote, found '{}'", name, lineno,
               cells.size() + 1, delim == '\t' ? std::string("\\t") : std::string(1, delim), line[k]);
        ++k;
      }
      cells.push_back(std::move(cell));
      end = k;
    } else {
      std::size_t k = line.find(delim, i);
      end = k == std::string_view::npos ? n : k;
      cells.emplace_back(trim(line.substr(i, end - i), delim));
    }
    if (spans) spans->emplace_back(i, end);
    if (end >= n) break;
    i = end + 1;
  }
}

// The delimiter of the header line: the most frequent of , ; and tab (comma on a tie).
char detect_delimiter(std::string_view header) {
  std::size_t commas = 0, semis = 0, tabs = 0;
  bool quoted = false;
  for (char c : header) {
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    commas += c == ',';
    semis += c == ';';
    tabs += c == '\t';
  }
  if (semis > commas && semis >= tabs) return ';';
  if (tabs > commas && tabs > semis) return '\t';
  return ',';
}

bool parse_number(std::string_view s, double& v) {
  if (s.starts_with('+')) s.remove_prefix(1);
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ptr != s.data() + s.size()) return false;
  if (ec == std::errc::result_out_of_range) {
    v = std::numeric_limits<double>::infinity();  // reported as out of range by the caller
    return true;
  }
  return ec == std::errc();
}

[[noreturn]] void cell_fail(const std::string& name, std::int64_t line, std::size_t col, const std::string& column,
                            const std::string& what) {
  fail("[csv] {}:{}: column {} ({}): {}", name, line, col + 1, column, what);
}

[[noreturn]] void cell_fail(const CsvHeader& h, std::int64_t line, std::size_t col, const std::string& what) {
  cell_fail(h.name, line, col, h.columns[col], what);
}

double number_cell(const CsvHeader& h, std::int64_t line, std::size_t col, const std::string& cell) {
  double v = 0;
  if (cell.empty()) cell_fail(h, line, col, "expected a number, found an empty cell");
  if (!parse_number(cell, v)) cell_fail(h, line, col, fmt::format("expected a number, found {}", csv_shown(cell)));
  if (std::isnan(v)) cell_fail(h, line, col, fmt::format("expected a finite number, found NaN ({})", csv_shown(cell)));
  if (std::isinf(v))
    cell_fail(h, line, col, fmt::format("expected a finite number, found {} (infinite or out of range)", csv_shown(cell)));
  return v;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// "HH:MM:SS:FF.fff" (";" accepted before the frames, as drop-frame timecode writes it).
CsvTimecode parse_timecode(const CsvHeader& h, std::int64_t line, std::size_t col, const std::string& cell) {
  auto bad = [&](const std::string& why) {
    cell_fail(h, line, col, fmt::format("expected a timecode HH:MM:SS:FF.fff, found {}{}", csv_shown(cell), why));
  };
  if (cell.empty()) bad(" (an empty cell)");
  std::vector<std::string_view> parts;
  std::string_view s = cell;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == ':' || (s[i] == ';' && parts.size() == 2)) {
      parts.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  }
  if (parts.size() != 4) bad("");
  for (int k = 0; k < 3; ++k)
    if (!all_digits(parts[k]) || parts[k].size() > 2) bad("");
  std::string_view ff = parts[3];
  std::size_t dot = ff.find('.');
  if (!all_digits(ff.substr(0, dot)) || (dot != std::string_view::npos && !all_digits(ff.substr(dot + 1)))) bad("");
  int hh = std::stoi(std::string(parts[0])), mm = std::stoi(std::string(parts[1])), ss = std::stoi(std::string(parts[2]));
  if (hh > 23) bad(" (hours above 23)");
  if (mm > 59) bad(" (minutes above 59)");
  if (ss > 59) bad(" (seconds above 59)");
  CsvTimecode tc;
  tc.seconds_of_day = hh * 3600 + mm * 60 + ss;
  if (!parse_number(ff, tc.frame) || !std::isfinite(tc.frame) || tc.frame > 1e6) bad(" (frame number)");
  return tc;
}

constexpr double kDay = 86400.0;

}  // namespace

// ---- the header -------------------------------------------------------------------------

CsvHeader read_csv_header(CsvLineReader& reader, const std::vector<std::string>& channels,
                          const CsvImportOptions& opt) {
  const std::string& name = reader.name();
  const std::vector<std::string> channel_low = check_csv_channels(channels, name);
  std::map<std::string, std::size_t> channel_index;
  for (std::size_t c = 0; c < channel_low.size(); ++c) channel_index[channel_low[c]] = c;

  std::string line;
  bool got = false;
  while ((got = reader.next(line)) && blank_csv_line(line)) {
  }
  if (!got) fail("[csv] {}: the file is empty (expected a header row naming the columns, then one row per frame)", name);
  CsvHeader h;
  h.name = name;
  h.line = reader.line();
  h.text = line;
  h.delimiter = detect_delimiter(line);
  split(line, h.delimiter, name, h.line, h.columns);
  const std::vector<std::string>& header = h.columns;
  const std::size_t ncols = header.size();

  // A header, not numbers; every column named once.
  {
    double v;
    bool numeric = std::all_of(header.begin(), header.end(), [&](const std::string& c) { return parse_number(c, v); });
    if (numeric)
      fail("[csv] {}:{}: expected a header row naming the columns (e.g. Timecode,BlendshapeCount,EyeBlinkLeft,... "
           "or time,JawOpen,...), found numbers",
           name, h.line);
  }
  std::map<std::string, std::size_t> column_index;
  for (std::size_t i = 0; i < ncols; ++i) {
    if (header[i].empty()) fail("[csv] {}:{}: column {} has no name in the header", name, h.line, i + 1);
    auto [it, fresh] = column_index.emplace(csv_lower(header[i]), i);
    if (!fresh)
      fail("[csv] {}:{}: columns {} ({}) and {} ({}) have the same name (names are case-insensitive)", name, h.line,
           it->second + 1, header[it->second], i + 1, header[i]);
  }
  auto find_column = [&](std::string_view n) -> std::ptrdiff_t {
    auto it = column_index.find(csv_lower(n));
    return it == column_index.end() ? -1 : static_cast<std::ptrdiff_t>(it->second);
  };

  const std::ptrdiff_t tc_col = find_column("timecode");
  h.layout = opt.layout == CsvLayout::automatic ? (tc_col >= 0 ? CsvLayout::live_link_face : CsvLayout::plain)
                                                : opt.layout;
  std::ptrdiff_t time_col = -1;
  if (h.layout == CsvLayout::live_link_face) {
    if (tc_col < 0)
      fail("[csv] {}:{}: no time column: the Live Link Face layout has a 'Timecode' column first, found {}", name,
           h.line, csv_join(header, 4));
    time_col = tc_col;
    h.count_column = find_column("blendshapecount");
  } else if (!opt.time_column.empty()) {
    time_col = find_column(opt.time_column);
    if (time_col < 0)
      fail("[csv] {}:{}: no time column: expected a column named '{}', found {}", name, h.line, opt.time_column,
           csv_join(header, 4));
  } else {
    for (const char* n : {"time", "time_s", "seconds", "t", "timestamp"})
      if ((time_col = find_column(n)) >= 0) break;
    if (time_col < 0)
      fail("[csv] {}:{}: no time column: expected a column named time (or time_s, seconds, t, timestamp) in "
           "seconds, or a Live Link Face 'Timecode'; found {}",
           name, h.line, csv_join(header, 4));
  }
  h.time_column = static_cast<std::size_t>(time_col);

  // Which column feeds which channel.
  h.channel_count = channels.size();
  h.column_channel.assign(ncols, -1);
  std::vector<bool> channel_found(channels.size(), false);
  for (std::size_t i = 0; i < ncols; ++i) {
    if (static_cast<std::ptrdiff_t>(i) == time_col || static_cast<std::ptrdiff_t>(i) == h.count_column) continue;
    auto it = channel_index.find(csv_lower(header[i]));
    if (it == channel_index.end()) {
      h.unknown_columns.push_back(header[i]);
      continue;
    }
    h.column_channel[i] = static_cast<std::ptrdiff_t>(it->second);
    channel_found[it->second] = true;
  }
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (!channel_found[c]) h.missing_channels.push_back(channels[c]);
  return h;
}

// ---- the clock --------------------------------------------------------------------------

CsvClock::CsvClock(const CsvHeader& header, double rate)
    : timecodes_(header.layout == CsvLayout::live_link_face),
      name_(header.name),
      column_(header.columns.at(header.time_column)),
      column_index_(header.time_column),
      rate_(rate) {
  if (timecodes_ && !(rate > 0 && std::isfinite(rate)))
    fail("[csv] {}: Live Link Face timecodes need a frame rate above 0, got {}", name_, rate);
}

void CsvClock::check_frame(const CsvRowTime& t) const {
  if (timecodes_ && t.timecode.frame >= rate_)
    cell_fail(name_, t.line, column_index_, column_,
              fmt::format("frame number {} in {} is not below the frame rate {}", t.timecode.frame, csv_shown(t.text),
                          rate_));
}

double CsvClock::advance(const CsvRowTime& t) {
  double s = t.seconds;
  if (timecodes_) {
    s = day_ + t.timecode.seconds_of_day + t.timecode.frame / rate_;
    // Far behind the previous row: the timecode wrapped at midnight, not a step back.
    if (started_ && s <= previous_.seconds && previous_.seconds - s > kDay / 2) {
      day_ += kDay;
      s += kDay;
    }
  }
  if (started_ && s <= previous_.seconds) {
    const bool repeats = s == previous_.seconds;
    std::string what;
    if (timecodes_ && repeats)
      what = fmt::format("timecode {} repeats the time stamp of line {} ({}); expected strictly increasing times",
                         csv_shown(t.text), previous_.line, previous_.text);
    else if (timecodes_)
      what = fmt::format("timecode {} goes backwards (line {} has {}); expected strictly increasing times",
                         csv_shown(t.text), previous_.line, previous_.text);
    else if (repeats)
      what = fmt::format("time {} repeats the time stamp of line {}; expected strictly increasing times", s,
                         previous_.line);
    else
      what = fmt::format("time {} goes backwards (line {} has {}); expected strictly increasing times", s,
                         previous_.line, previous_.seconds);
    cell_fail(name_, t.line, column_index_, column_, what);
  }
  previous_ = t;
  previous_.seconds = s;
  started_ = true;
  return s;
}

// ---- rows -------------------------------------------------------------------------------

void parse_csv_row(const CsvHeader& h, std::string_view text, std::int64_t ln, CsvClock* clock, CsvRow& row) {
  const std::size_t ncols = h.columns.size();
  split(text, h.delimiter, h.name, ln, row.cells, &row.spans);
  if (row.cells.size() != ncols)
    fail("[csv] {}:{}: expected {} cells, as in the header (line {}), found {}", h.name, ln, ncols, h.line,
         row.cells.size());
  const std::vector<std::string>& cells = row.cells;
  row.time.line = ln;
  row.time.text = cells[h.time_column];
  if (h.layout == CsvLayout::live_link_face) {
    row.time.timecode = parse_timecode(h, ln, h.time_column, cells[h.time_column]);
    if (h.count_column >= 0) {
      const auto count_col = static_cast<std::size_t>(h.count_column);
      const double expected = static_cast<double>(ncols - count_col - 1);
      if (number_cell(h, ln, count_col, cells[count_col]) != expected)
        cell_fail(h, ln, count_col,
                  fmt::format("expected {} (the number of columns after it), found {}", expected,
                              csv_shown(cells[count_col])));
    }
    if (clock) clock->check_frame(row.time);
  } else {
    row.time.seconds = number_cell(h, ln, h.time_column, cells[h.time_column]);
  }
  if (clock) row.time.seconds = clock->advance(row.time);
  row.values.assign(h.channel_count, 0.0f);
  for (std::size_t i = 0; i < ncols; ++i) {
    if (h.column_channel[i] < 0) continue;
    double v = number_cell(h, ln, i, cells[i]);
    if (std::abs(v) > std::numeric_limits<float>::max())
      cell_fail(h, ln, i, fmt::format("value {} is outside the float32 range", csv_shown(cells[i])));
    row.values[static_cast<std::size_t>(h.column_channel[i])] = static_cast<float>(v);
  }
}

std::string rewrite_csv_row(const CsvHeader& h, std::string_view text, const CsvRow& row, std::span<const float> values) {
  std::string out;
  out.reserve(text.size() + 16);
  std::size_t at = 0;
  for (std::size_t i = 0; i < h.columns.size(); ++i) {
    if (h.column_channel[i] < 0) continue;
    const auto [begin, end] = row.spans[i];
    out.append(text.substr(at, begin - at));
    append_shortest(out, values[static_cast<std::size_t>(h.column_channel[i])]);
    at = end;
  }
  out.append(text.substr(at));
  return out;
}

}  // namespace mograd
