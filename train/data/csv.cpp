#include "train/data/csv.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <streambuf>
#include <system_error>

#include <fmt/format.h>

#include "tensor/error.h"
#include "train/data/csv_rows.h"
#include "train/data/finite_frames.h"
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

// What a Live Link Face timecode can hold (format_csv): rates up to 10 kHz and times within
// ±10^12 s keep its 64-bit milli-frame counts far from overflow.
constexpr double kMaxTimecodeFps = 1e4;
constexpr double kMaxTimecodeSeconds = 1e12;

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

CsvImportResult import_stream(std::streambuf* buf, const std::string& name, const std::vector<std::string>& channels,
                              const CsvImportOptions& opt) {
  CsvLineReader reader(buf, name, std::max<std::size_t>(opt.max_line_bytes, 16));
  const CsvHeader header = read_csv_header(reader, channels, opt);
  CsvImportResult res;
  res.layout = header.layout;
  res.unknown_columns = header.unknown_columns;
  res.missing_channels = header.missing_channels;
  if (res.missing_channels.size() == channels.size())
    fail("[csv] {}:{}: none of the columns ({}) is a channel of the rig (expected names such as {})", name,
         header.line, csv_join(res.unknown_columns, 6), csv_join(channels, 4));

  // The rows. Plain times are checked as they come; a Live Link Face take's rate is told
  // from all its timecodes, so its clock runs once every row is in.
  const bool llf = header.layout == CsvLayout::live_link_face;
  const std::size_t C = channels.size();
  std::vector<float> values;
  std::vector<double> times;
  std::vector<CsvRowTime> stamps;  // Live Link Face
  std::optional<CsvClock> plain_clock;
  if (!llf) plain_clock.emplace(header, 0.0);
  CsvRow row;
  std::string line;
  while (reader.next(line)) {
    if (blank_csv_line(line)) continue;
    parse_csv_row(header, line, reader.line(), plain_clock ? &*plain_clock : nullptr, row);
    if (llf)
      stamps.push_back(row.time);
    else
      times.push_back(row.time.seconds);
    values.insert(values.end(), row.values.begin(), row.values.end());
  }
  const std::size_t T = values.size() / C;
  if (T == 0) fail("[csv] {}: has a header (line {}) but no data rows (expected one row per frame)", name, header.line);

  if (llf) {
    // The capture rate.
    double max_frame = 0;
    bool rolls_over = false;
    for (std::size_t r = 0; r < T; ++r) {
      max_frame = std::max(max_frame, std::floor(stamps[r].timecode.frame));
      if (r > 0 && stamps[r].timecode.seconds_of_day != stamps[r - 1].timecode.seconds_of_day) rolls_over = true;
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
    CsvClock clock(header, rate);
    for (const CsvRowTime& s : stamps) clock.check_frame(s);
    for (const CsvRowTime& s : stamps) times.push_back(clock.advance(s));
    res.start_seconds = times[0];
    res.start_timecode = stamps[0].text;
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
  if (s.find_first_of("\r\n") != std::string::npos) fail("[csv] a column name holds a line break: {}", csv_shown(s));
  bool quote = s.find_first_of(",;\t\"") != std::string::npos || s.empty() || s.front() == ' ' || s.back() == ' ';
  if (!quote) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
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
  const std::vector<std::string> channel_low = check_csv_channels(channels, "sequence " + id);
  const std::vector<double> time = seq.time.to_vector();
  const Tensor values_t = data_t.dtype() == Dtype::f32 ? data_t : data_t.to(Dtype::f32);
  const float* values = values_t.data<float>();
  for (const auto& [what, t] : {std::pair{"time", &seq.time}, std::pair{which, &values_t}})
    if (const std::string bad = first_non_finite_frame(*t, channels); !bad.empty())
      fail("[csv] sequence {}: {}: expected finite values, found {} (nothing written)", id, what, bad);
  for (std::int64_t r = 1; r < T; ++r)
    if (time[r] <= time[r - 1])
      fail("[csv] sequence {}: time is not strictly increasing at frame {} ({} after {})", id, r, time[r], time[r - 1]);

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
    std::string l = csv_lower(columns[k]);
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
    // Timecodes count frames within a second in 1/1000 of a frame, in 64-bit integers: a rate
    // or a time far beyond any capture's would overflow them (found by fuzz_csv: time stamps
    // 1.8e-27 s apart made a rate of 5.6e26 fps).
    if (fps > kMaxTimecodeFps)
      fail("[csv] sequence {}: a frame rate of {} fps is above the {} fps the Live Link Face layout can write", id,
           fps, kMaxTimecodeFps);
    per_second = std::llround(fps * 1000);
    if (!std::isfinite(opt.start_seconds)) fail("[csv] export: start_seconds is {}", opt.start_seconds);
    for (std::int64_t r = 0; r < T; ++r)
      if (!(std::fabs(opt.start_seconds + time[r]) < kMaxTimecodeSeconds))
        fail("[csv] sequence {}: frame {} is at {} s, beyond the {:g} s a Live Link Face timecode can write", id, r,
             opt.start_seconds + time[r], kMaxTimecodeSeconds);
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
