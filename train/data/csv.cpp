#include "train/data/csv.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <streambuf>
#include <system_error>

#include <fmt/format.h>

#include "tensor/error.h"
#include "train/io/text_file.h"

namespace mograd {

const std::vector<std::string>& live_link_face_columns() {
  static const std::vector<std::string> names = {
      "EyeBlinkLeft", "EyeLookDownLeft", "EyeLookInLeft", "EyeLookOutLeft", "EyeLookUpLeft", "EyeSquintLeft",
      "EyeWideLeft", "EyeBlinkRight", "EyeLookDownRight", "EyeLookInRight", "EyeLookOutRight", "EyeLookUpRight",
      "EyeSquintRight", "EyeWideRight", "JawForward", "JawRight", "JawLeft", "JawOpen", "MouthClose",
      "MouthFunnel", "MouthPucker", "MouthRight", "MouthLeft", "MouthSmileLeft", "MouthSmileRight",
      "MouthFrownLeft", "MouthFrownRight", "MouthDimpleLeft", "MouthDimpleRight", "MouthStretchLeft",
      "MouthStretchRight", "MouthRollLower", "MouthRollUpper", "MouthShrugLower", "MouthShrugUpper",
      "MouthPressLeft", "MouthPressRight", "MouthLowerDownLeft", "MouthLowerDownRight", "MouthUpperUpLeft",
      "MouthUpperUpRight", "BrowDownLeft", "BrowDownRight", "BrowInnerUp", "BrowOuterUpLeft", "BrowOuterUpRight",
      "CheekPuff", "CheekSquintLeft", "CheekSquintRight", "NoseSneerLeft", "NoseSneerRight", "TongueOut",
      "HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll", "RightEyeYaw",
      "RightEyePitch", "RightEyeRoll"};
  return names;
}

namespace {

constexpr double kDay = 86400.0;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// A cell as it appears in a message: quoted, cut short.
std::string shown(std::string_view s) {
  if (s.size() > 40) return fmt::format("'{}...'", s.substr(0, 40));
  return fmt::format("'{}'", s);
}

std::string join(const std::vector<std::string>& v, std::size_t limit = 8) {
  std::string out;
  for (std::size_t i = 0; i < v.size() && i < limit; ++i) out += (i ? ", " : "") + v[i];
  if (v.size() > limit) out += fmt::format(", ... ({} in all)", v.size());
  return out;
}

// Reads lines of at most `max` bytes; counts them from 1; drops "\r" and a UTF-8 BOM.
class LineReader {
 public:
  LineReader(std::streambuf* buf, const std::string& name, std::size_t max) : buf_(buf), name_(name), max_(max) {}
  bool next(std::string& out) {
    out.clear();
    int c = buf_->sbumpc();
    if (c == std::char_traits<char>::eof()) return false;
    ++line_;
    while (c != std::char_traits<char>::eof() && c != '\n') {
      if (out.size() >= max_)
        fail("[csv] {}:{}: line is longer than {} bytes (is this a CSV file?)", name_, line_, max_);
      if (c == 0) fail("[csv] {}:{}: contains a NUL byte (is this a CSV file?)", name_, line_);
      out.push_back(static_cast<char>(c));
      c = buf_->sbumpc();
    }
    if (!out.empty() && out.back() == '\r') out.pop_back();
    if (line_ == 1 && out.starts_with("\xEF\xBB\xBF")) out.erase(0, 3);
    return true;
  }
  std::int64_t line() const { return line_; }

 private:
  std::streambuf* buf_;
  const std::string& name_;
  std::size_t max_;
  std::int64_t line_ = 0;
};

bool blank(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t'; });
}

std::string_view trim(std::string_view s, char delim) {
  auto ws = [delim](char c) { return (c == ' ' || c == '\t') && c != delim; };
  while (!s.empty() && ws(s.front())) s.remove_prefix(1);
  while (!s.empty() && ws(s.back())) s.remove_suffix(1);
  return s;
}

// Splits one line into cells (RFC 4180 quotes within the line; no embedded newlines).
std::vector<std::string> split(std::string_view line, char delim, const std::string& name, std::int64_t lineno) {
  std::vector<std::string> cells;
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (true) {
    std::size_t j = i;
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
      if (!closed)
        fail("[csv] {}:{}: column {}: a quoted cell has no closing quote", name, lineno, cells.size() + 1);
      while (k < n && line[k] != delim) {
        if (line[k] != ' ' && line[k] != '\t')
          fail("[csv] {}:{}: column {}: expected '{}' after the closing quote, found '{}'", name, lineno,
               cells.size() + 1, delim == '\t' ? std::string("\\t") : std::string(1, delim), line[k]);
        ++k;
      }
      cells.push_back(std::move(cell));
      if (k >= n) break;
      i = k + 1;
    } else {
      std::size_t k = line.find(delim, i);
      std::string_view cell = line.substr(i, k == std::string_view::npos ? std::string_view::npos : k - i);
      cells.emplace_back(trim(cell, delim));
      if (k == std::string_view::npos) break;
      i = k + 1;
    }
  }
  return cells;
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

struct Ctx {
  const std::string& name;
  const std::vector<std::string>& header;
};

[[noreturn]] void cell_fail(const Ctx& ctx, std::int64_t line, std::size_t col, const std::string& what) {
  fail("[csv] {}:{}: column {} ({}): {}", ctx.name, line, col + 1, ctx.header[col], what);
}

double number_cell(const Ctx& ctx, std::int64_t line, std::size_t col, const std::string& cell) {
  double v = 0;
  if (cell.empty()) cell_fail(ctx, line, col, "expected a number, found an empty cell");
  if (!parse_number(cell, v)) cell_fail(ctx, line, col, fmt::format("expected a number, found {}", shown(cell)));
  if (std::isnan(v)) cell_fail(ctx, line, col, fmt::format("expected a finite number, found NaN ({})", shown(cell)));
  if (std::isinf(v))
    cell_fail(ctx, line, col, fmt::format("expected a finite number, found {} (infinite or out of range)", shown(cell)));
  return v;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

struct Timecode {
  int seconds_of_day = 0;  // HH*3600 + MM*60 + SS
  double frame = 0;        // FF.fff
};

// "HH:MM:SS:FF.fff" (";" accepted before the frames, as drop-frame timecode writes it).
Timecode parse_timecode(const Ctx& ctx, std::int64_t line, std::size_t col, const std::string& cell) {
  auto bad = [&](const std::string& why) {
    cell_fail(ctx, line, col, fmt::format("expected a timecode HH:MM:SS:FF.fff, found {}{}", shown(cell), why));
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
  Timecode tc;
  tc.seconds_of_day = hh * 3600 + mm * 60 + ss;
  if (!parse_number(ff, tc.frame) || !std::isfinite(tc.frame) || tc.frame > 1e6) bad(" (frame number)");
  return tc;
}

// The smallest common rate at or above `candidate` if within 10% of it, else `candidate`.
double snap_rate(double candidate) {
  static const double rates[] = {24, 25, 30, 48, 50, 60, 72, 90, 100, 120, 240};
  for (double r : rates)
    if (r >= candidate) return r <= candidate * 1.1 ? r : candidate;
  return candidate;
}

// 1 / median step, snapped to an integer (or an NTSC rate) within 0.5%.
double estimate_fps(const std::vector<double>& t) {
  if (t.size() < 2) return 0.0;
  std::vector<double> dt(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) dt[i - 1] = t[i] - t[i - 1];
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  double est = 1.0 / dt[dt.size() / 2];
  double best = est, best_err = 0.005;
  for (double c : {std::round(est), 23.976, 29.97, 59.94}) {
    double err = std::abs(c - est) / est;
    if (c > 0 && err <= best_err) best = c, best_err = err;
  }
  return best;
}

std::vector<std::string> check_channels(const std::vector<std::string>& channels, const char* what) {
  if (channels.empty()) fail("[csv] {}: the channel list is empty", what);
  std::map<std::string, std::string> seen;
  std::vector<std::string> low;
  for (const auto& c : channels) {
    if (c.empty()) fail("[csv] {}: the channel list holds an empty name", what);
    std::string l = lower(c);
    auto [it, fresh] = seen.emplace(l, c);
    if (!fresh) fail("[csv] {}: channels '{}' and '{}' differ only in case", what, it->second, c);
    low.push_back(std::move(l));
  }
  return low;
}

CsvImportResult import_stream(std::streambuf* buf, const std::string& name, const std::vector<std::string>& channels,
                              const CsvImportOptions& opt) {
  const std::vector<std::string> channel_low = check_channels(channels, name.c_str());
  std::map<std::string, std::size_t> channel_index;
  for (std::size_t c = 0; c < channel_low.size(); ++c) channel_index[channel_low[c]] = c;

  LineReader reader(buf, name, std::max<std::size_t>(opt.max_line_bytes, 16));
  std::string line;
  bool got = false;
  while ((got = reader.next(line)) && blank(line)) {
  }
  if (!got) fail("[csv] {}: the file is empty (expected a header row naming the columns, then one row per frame)", name);
  const std::int64_t header_line = reader.line();
  const char delim = detect_delimiter(line);
  const std::vector<std::string> header = split(line, delim, name, header_line);
  const std::size_t ncols = header.size();
  const Ctx ctx{name, header};

  // A header, not numbers; every column named once.
  {
    double v;
    bool numeric = std::all_of(header.begin(), header.end(), [&](const std::string& h) { return parse_number(h, v); });
    if (numeric)
      fail("[csv] {}:{}: expected a header row naming the columns (e.g. Timecode,BlendshapeCount,EyeBlinkLeft,... "
           "or time,JawOpen,...), found numbers",
           name, header_line);
  }
  std::map<std::string, std::size_t> column_index;
  for (std::size_t i = 0; i < ncols; ++i) {
    if (header[i].empty()) fail("[csv] {}:{}: column {} has no name in the header", name, header_line, i + 1);
    auto [it, fresh] = column_index.emplace(lower(header[i]), i);
    if (!fresh)
      fail("[csv] {}:{}: columns {} ({}) and {} ({}) have the same name (names are case-insensitive)", name,
           header_line, it->second + 1, header[it->second], i + 1, header[i]);
  }
  auto find_column = [&](std::string_view n) -> std::ptrdiff_t {
    auto it = column_index.find(lower(n));
    return it == column_index.end() ? -1 : static_cast<std::ptrdiff_t>(it->second);
  };

  CsvImportResult res;
  const std::ptrdiff_t tc_col = find_column("timecode");
  res.layout = opt.layout == CsvLayout::automatic ? (tc_col >= 0 ? CsvLayout::live_link_face : CsvLayout::plain)
                                                  : opt.layout;
  const bool llf = res.layout == CsvLayout::live_link_face;
  std::ptrdiff_t time_col = -1, count_col = -1;
  if (llf) {
    if (tc_col < 0)
      fail("[csv] {}:{}: no time column: the Live Link Face layout has a 'Timecode' column first, found {}", name,
           header_line, join(header, 4));
    time_col = tc_col;
    count_col = find_column("blendshapecount");
  } else if (!opt.time_column.empty()) {
    time_col = find_column(opt.time_column);
    if (time_col < 0)
      fail("[csv] {}:{}: no time column: expected a column named '{}', found {}", name, header_line, opt.time_column,
           join(header, 4));
  } else {
    for (const char* n : {"time", "time_s", "seconds", "t", "timestamp"})
      if ((time_col = find_column(n)) >= 0) break;
    if (time_col < 0)
      fail("[csv] {}:{}: no time column: expected a column named time (or time_s, seconds, t, timestamp) in "
           "seconds, or a Live Link Face 'Timecode'; found {}",
           name, header_line, join(header, 4));
  }

  // Which column feeds which channel.
  const std::size_t C = channels.size();
  std::vector<std::ptrdiff_t> col_channel(ncols, -1);
  std::vector<bool> channel_found(C, false);
  std::size_t matched = 0;
  for (std::size_t i = 0; i < ncols; ++i) {
    if (static_cast<std::ptrdiff_t>(i) == time_col || static_cast<std::ptrdiff_t>(i) == count_col) continue;
    auto it = channel_index.find(lower(header[i]));
    if (it == channel_index.end()) {
      res.unknown_columns.push_back(header[i]);
      continue;
    }
    col_channel[i] = static_cast<std::ptrdiff_t>(it->second);
    channel_found[it->second] = true;
    ++matched;
  }
  for (std::size_t c = 0; c < C; ++c)
    if (!channel_found[c]) res.missing_channels.push_back(channels[c]);
  if (matched == 0)
    fail("[csv] {}:{}: none of the columns ({}) is a channel of the rig (expected names such as {})", name,
         header_line, join(res.unknown_columns, 6), join(channels, 4));

  // The rows.
  std::vector<float> values;
  std::vector<double> times;          // plain: seconds as written
  std::vector<Timecode> timecodes;    // Live Link Face
  std::vector<std::string> tc_text;   // the Timecode cells, for messages
  std::vector<std::int64_t> lines;
  const double expected_count = count_col >= 0 ? static_cast<double>(ncols - static_cast<std::size_t>(count_col) - 1) : 0;
  while (reader.next(line)) {
    if (blank(line)) continue;
    const std::int64_t ln = reader.line();
    std::vector<std::string> cells = split(line, delim, name, ln);
    if (cells.size() != ncols)
      fail("[csv] {}:{}: expected {} cells, as in the header (line {}), found {}", name, ln, ncols, header_line,
           cells.size());
    const std::size_t row = lines.size();
    lines.push_back(ln);
    if (llf) {
      timecodes.push_back(parse_timecode(ctx, ln, static_cast<std::size_t>(time_col), cells[time_col]));
      tc_text.push_back(cells[time_col]);
      if (count_col >= 0) {
        double n = number_cell(ctx, ln, static_cast<std::size_t>(count_col), cells[count_col]);
        if (n != expected_count)
          cell_fail(ctx, ln, static_cast<std::size_t>(count_col),
                    fmt::format("expected {} (the number of columns after it), found {}", expected_count,
                                shown(cells[count_col])));
      }
    } else {
      double t = number_cell(ctx, ln, static_cast<std::size_t>(time_col), cells[time_col]);
      if (row > 0 && t <= times.back())
        cell_fail(ctx, ln, static_cast<std::size_t>(time_col),
                  t == times.back()
                      ? fmt::format("time {} repeats the time stamp of line {}; expected strictly increasing times", t,
                                    lines[row - 1])
                      : fmt::format("time {} goes backwards (line {} has {}); expected strictly increasing times", t,
                                    lines[row - 1], times.back()));
      times.push_back(t);
    }
    values.resize(values.size() + C, 0.0f);
    float* out = values.data() + row * C;
    for (std::size_t i = 0; i < ncols; ++i) {
      if (col_channel[i] < 0) continue;
      double v = number_cell(ctx, ln, i, cells[i]);
      if (std::abs(v) > std::numeric_limits<float>::max())
        cell_fail(ctx, ln, i, fmt::format("value {} is outside the float32 range", shown(cells[i])));
      out[col_channel[i]] = static_cast<float>(v);
    }
  }
  const std::size_t T = lines.size();
  if (T == 0) fail("[csv] {}: has a header (line {}) but no data rows (expected one row per frame)", name, header_line);

  if (llf) {
    // The capture rate.
    double max_frame = 0;
    bool rolls_over = false;
    for (std::size_t r = 0; r < T; ++r) {
      max_frame = std::max(max_frame, std::floor(timecodes[r].frame));
      if (r > 0 && timecodes[r].seconds_of_day != timecodes[r - 1].seconds_of_day) rolls_over = true;
    }
    double rate;
    if (opt.fps > 0) {
      rate = opt.fps;
      res.fps_source = "option";
    } else if (rolls_over || max_frame + 1 > 60) {
      rate = snap_rate(max_frame + 1);
      res.fps_source = "timecode";
    } else {
      rate = 60;
      res.fps_source = "default";
    }
    for (std::size_t r = 0; r < T; ++r)
      if (timecodes[r].frame >= rate)
        cell_fail(ctx, lines[r], static_cast<std::size_t>(time_col),
                  fmt::format("frame number {} in {} is not below the frame rate {}", timecodes[r].frame,
                              shown(tc_text[r]), rate));
    // Seconds, unwrapping midnight.
    double day = 0;
    times.resize(T);
    for (std::size_t r = 0; r < T; ++r) {
      double t = day + timecodes[r].seconds_of_day + timecodes[r].frame / rate;
      if (r > 0 && t <= times[r - 1] && times[r - 1] - t > kDay / 2) {
        day += kDay;
        t += kDay;
      }
      if (r > 0 && t <= times[r - 1])
        cell_fail(ctx, lines[r], static_cast<std::size_t>(time_col),
                  t == times[r - 1]
                      ? fmt::format("timecode {} repeats the time stamp of line {} ({}); expected strictly "
                                    "increasing times",
                                    shown(tc_text[r]), lines[r - 1], tc_text[r - 1])
                      : fmt::format("timecode {} goes backwards (line {} has {}); expected strictly increasing "
                                    "times",
                                    shown(tc_text[r]), lines[r - 1], tc_text[r - 1]));
      times[r] = t;
    }
    res.start_seconds = times[0];
    res.start_timecode = tc_text[0];
    if (opt.zero_time) {
      const double t0 = times[0];
      for (double& t : times) t -= t0;
    }
    res.sequence.fps = rate;
  } else if (opt.fps > 0) {
    res.sequence.fps = opt.fps;
    res.fps_source = "option";
  } else {
    res.sequence.fps = estimate_fps(times);
    res.fps_source = T >= 2 ? "estimated" : "unknown";
  }
  if (res.sequence.fps > 0)
    for (std::size_t r = 1; r < T; ++r)
      if (times[r] - times[r - 1] > 1.5 / res.sequence.fps) ++res.gaps;

  res.sequence.id = std::filesystem::path(name).stem().string();
  res.sequence.time = Tensor::from(std::span<const double>(times), {static_cast<std::int64_t>(T)}, Dtype::f64);
  res.sequence.clean = Tensor::empty({static_cast<std::int64_t>(T), static_cast<std::int64_t>(C)}, Dtype::f32);
  if (!values.empty()) std::memcpy(res.sequence.clean.data<float>(), values.data(), values.size() * sizeof(float));
  return res;
}

// ---- export -----------------------------------------------------------------------------

std::string csv_name(const std::string& s) {
  if (s.find_first_of("\r\n") != std::string::npos) fail("[csv] a column name holds a line break: {}", shown(s));
  bool quote = s.find_first_of(",;\t\"") != std::string::npos || s.empty() || s.front() == ' ' || s.back() == ' ';
  if (!quote) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

template <class F> void append_shortest(std::string& out, F v) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, ptr);
}

}  // namespace

CsvImportResult import_csv_text(std::string_view text, const std::string& name, const std::vector<std::string>& channels,
                                const CsvImportOptions& options) {
  std::stringbuf buf{std::string(text), std::ios::in};
  return import_stream(&buf, name, channels, options);
}

CsvImportResult import_csv(const std::string& path, const std::vector<std::string>& channels,
                           const CsvImportOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail("[csv] {}: is a directory, expected a CSV file", path);
  std::filebuf buf;
  if (!buf.open(path, std::ios::in | std::ios::binary)) fail("[csv] {}: cannot open: {}", path, std::strerror(errno));
  return import_stream(&buf, path, channels, options);
}

std::string format_csv(const Sequence& seq, const std::vector<std::string>& channels, const CsvExportOptions& opt,
                       CsvExportResult* result) {
  const char* which = opt.noisy ? "noisy" : "clean";
  const Tensor& data_t = opt.noisy ? seq.noisy : seq.clean;
  const std::string id = seq.id.empty() ? std::string("(unnamed)") : seq.id;
  if (!data_t.defined()) fail("[csv] sequence {}: has no {} data to export", id, which);
  if (data_t.rank() != 2) fail("[csv] sequence {}: {} should be [T, C], found rank {}", id, which, data_t.rank());
  const std::int64_t T = data_t.shape()[0], C = data_t.shape()[1];
  if (C != static_cast<std::int64_t>(channels.size()))
    fail("[csv] sequence {}: {} has {} channels, the channel list {}", id, which, C, channels.size());
  if (!seq.time.defined() || seq.time.rank() != 1 || seq.time.shape()[0] != T)
    fail("[csv] sequence {}: time should be [{}] (one stamp per frame), found {}", id, T,
         seq.time.defined() ? seq.time.str().substr(0, 40) : std::string("none"));
  if (T == 0) fail("[csv] sequence {}: has no frames", id);
  const std::vector<std::string> channel_low = check_channels(channels, ("sequence " + id).c_str());
  const std::vector<double> time = seq.time.to_vector();
  const Tensor values_t = data_t.dtype() == Dtype::f32 ? data_t : data_t.to(Dtype::f32);
  const float* values = values_t.data<float>();
  for (std::int64_t r = 0; r < T; ++r) {
    if (!std::isfinite(time[r])) fail("[csv] sequence {}: time of frame {} is {}", id, r, time[r]);
    if (r > 0 && time[r] <= time[r - 1])
      fail("[csv] sequence {}: time is not strictly increasing at frame {} ({} after {})", id, r, time[r], time[r - 1]);
    for (std::int64_t c = 0; c < C; ++c)
      if (!std::isfinite(values[r * C + c]))
        fail("[csv] sequence {}: {} frame {} channel {} is {}", id, which, r, channels[c], values[r * C + c]);
  }

  const bool llf = opt.layout == CsvLayout::live_link_face;
  const std::vector<std::string>& columns =
      !opt.columns.empty() ? opt.columns : (llf ? live_link_face_columns() : channels);
  std::map<std::string, std::int64_t> channel_index;
  for (std::size_t c = 0; c < channel_low.size(); ++c) channel_index[channel_low[c]] = static_cast<std::int64_t>(c);
  CsvExportResult res;
  std::vector<std::int64_t> source(columns.size(), -1);
  std::vector<bool> used(channels.size(), false);
  std::map<std::string, std::string> seen_columns;
  for (std::size_t k = 0; k < columns.size(); ++k) {
    std::string l = lower(columns[k]);
    if (l == (llf ? "timecode" : "time") || (llf && l == "blendshapecount"))
      fail("[csv] export: '{}' cannot be a value column", columns[k]);
    auto [it, fresh] = seen_columns.emplace(l, columns[k]);
    if (!fresh) fail("[csv] export: columns '{}' and '{}' have the same name", it->second, columns[k]);
    auto ch = channel_index.find(l);
    if (ch == channel_index.end()) {
      res.zero_columns.push_back(columns[k]);
    } else {
      source[k] = ch->second;
      used[ch->second] = true;
    }
  }
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (!used[c]) res.unwritten_channels.push_back(channels[c]);

  double fps = 0;
  std::int64_t per_second = 0;  // milli-frames per second
  if (llf) {
    fps = opt.fps > 0 ? opt.fps : seq.fps > 0 ? seq.fps : std::round(estimate_fps(time));
    if (!(fps > 0) || !std::isfinite(fps))
      fail("[csv] sequence {}: the Live Link Face layout needs a frame rate: give one (the sequence has none and "
           "a single frame gives no estimate)",
           id);
    per_second = std::llround(fps * 1000);
    if (!std::isfinite(opt.start_seconds)) fail("[csv] export: start_seconds is {}", opt.start_seconds);
  }

  std::string out;
  out.reserve(static_cast<std::size_t>(T) * (columns.size() * 10 + 24) + 64);
  out += llf ? "Timecode,BlendshapeCount" : "time";
  for (const auto& c : columns) out += "," + csv_name(c);
  out += '\n';
  const std::string count = std::to_string(columns.size());
  std::int64_t prev_q = 0;
  for (std::int64_t r = 0; r < T; ++r) {
    if (llf) {
      const double t = opt.start_seconds + time[r];
      double s = std::floor(t);
      std::int64_t mf = std::llround((t - s) * fps * 1000);
      std::int64_t sec = static_cast<std::int64_t>(s);
      if (mf >= per_second) {
        mf -= per_second;
        sec += 1;
      }
      const std::int64_t q = sec * per_second + mf;
      if (r > 0 && q <= prev_q)
        fail("[csv] sequence {}: frames {} and {} ({} s and {} s) fall on the same timecode at {} fps (the "
             "format keeps 1/1000 of a frame)",
             id, r - 1, r, time[r - 1], time[r], fps);
      prev_q = q;
      const std::int64_t day_sec = ((sec % 86400) + 86400) % 86400;
      out += fmt::format("{:02}:{:02}:{:02}:{:02}.{:03},", day_sec / 3600, day_sec / 60 % 60, day_sec % 60, mf / 1000,
                         mf % 1000);
      out += count;
    } else {
      append_shortest(out, time[r]);
    }
    for (std::size_t k = 0; k < columns.size(); ++k) {
      out += ',';
      if (source[k] < 0)
        out += '0';
      else
        append_shortest(out, values[r * C + source[k]]);
    }
    out += '\n';
  }
  if (result) *result = std::move(res);
  return out;
}

CsvExportResult export_csv(const std::string& path, const Sequence& seq, const std::vector<std::string>& channels,
                           const CsvExportOptions& options) {
  CsvExportResult res;
  const std::string text = format_csv(seq, channels, options, &res);
  try {
    write_text_atomically(path, text);
  } catch (const Error& e) {
    fail("[csv] {}", e.what());
  }
  return res;
}

}  // namespace mograd
