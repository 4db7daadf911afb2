#include "train/cli/inpaint_guidance.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>

#include "tensor/error.h"
#include "train/data/csv.h"
#include "train/data/csv_rows.h"
#include "train/face/simulator.h"
#include "train/face/visemes.h"
#include "train/models/inpaint_apply.h"

namespace mograd {
namespace {

// Times as the take's: Live Link Face timecodes are not shifted to start at 0 (run_inpaint
// reads the take so too), so a keyframe file's rows line up with the take's frames.
CsvImportOptions unshifted() {
  CsvImportOptions o;
  o.zero_time = false;
  return o;
}

// The lines of `path` as a reader, and its header's names in lower case.
struct CsvLines {
  std::filebuf buf;
  CsvLineReader reader;
  std::vector<std::string> names;
  char delimiter = ',';

  explicit CsvLines(const std::string& path) : reader(&buf, path, CsvImportOptions{}.max_line_bytes) {
    if (!buf.open(path, std::ios::in | std::ios::binary)) fail("{}: cannot open: {}", path, std::strerror(errno));
    std::string line;
    while (reader.next(line) && blank_csv_line(line)) {}
    if (blank_csv_line(line)) fail("{}: empty, expected a header line", path);
    for (char d : {';', '\t'})
      if (std::count(line.begin(), line.end(), d) > std::count(line.begin(), line.end(), delimiter)) delimiter = d;
    names = split(line);
    for (std::string& n : names) n = csv_lower(n);
  }

  std::vector<std::string> split(std::string_view line) const {
    std::vector<std::string> cells;
    for (std::size_t start = 0;;) {
      const std::size_t end = std::min(line.find(delimiter, start), line.size());
      std::string_view cell = line.substr(start, end - start);
      while (!cell.empty() && (cell.front() == ' ' || cell.front() == '"')) cell.remove_prefix(1);
      while (!cell.empty() && (cell.back() == ' ' || cell.back() == '"' || cell.back() == '\r')) cell.remove_suffix(1);
      cells.emplace_back(cell);
      if (end == line.size()) return cells;
      start = end + 1;
    }
  }

  std::ptrdiff_t column(const char* name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : it - names.begin();
  }
};

void require_every_channel(const CsvImportResult& r, const std::string& path, const char* what) {
  if (!r.missing_channels.empty())
    fail("{}: no column for {} (a {} file gives every channel the model animates)", path,
         csv_join(r.missing_channels), what);
}

// The frame of the take nearest to `seconds`; outside the take by more than half a step is an error.
std::int64_t nearest_frame(const Tensor& time, double seconds, const std::string& path, std::int64_t row) {
  const double* t = time.data<double>();
  const std::int64_t T = time.shape()[0];
  const std::int64_t hi = std::lower_bound(t, t + T, seconds) - t;
  const std::int64_t f = hi == T || (hi > 0 && seconds - t[hi - 1] < t[hi] - seconds) ? hi - 1 : hi;
  const double half_step = T > 1 ? 0.5 * (t[T - 1] - t[0]) / static_cast<double>(T - 1) : 0.5;
  if (std::abs(t[f] - seconds) > half_step)
    fail("{}: keyframe {} at {} s is outside the take's time {} to {} s", path, row, seconds, t[0], t[T - 1]);
  return f;
}

Tensor keyframes_from(const std::string& path, const Sequence& take, const std::vector<std::string>& channels) {
  CsvImportOptions opts = unshifted();
  // A `frame` column names the frames themselves; otherwise the rows' times place them.
  const bool by_frame = CsvLines(path).column("frame") >= 0;
  if (by_frame) {
    opts.layout = CsvLayout::plain;
    opts.time_column = "frame";
  }
  const CsvImportResult r = import_csv(path, channels, opts);
  require_every_channel(r, path, "keyframes");
  const Sequence& k = r.sequence;
  const double* kt = k.time.data<double>();
  std::vector<std::int64_t> frames;
  for (std::int64_t i = 0; i < k.frames(); ++i) {
    if (!by_frame) {
      frames.push_back(nearest_frame(take.time, kt[i], path, i + 1));
      continue;
    }
    if (kt[i] != static_cast<double>(static_cast<std::int64_t>(kt[i])) || kt[i] < 0 || kt[i] >= take.frames())
      fail("{}: keyframe {} has frame {}, expected an integer in 0..{}", path, i + 1, kt[i], take.frames() - 1);
    frames.push_back(static_cast<std::int64_t>(kt[i]));
  }
  return keyframe_guidance(frames, k.clean, take.frames());
}

Tensor noisy_from(const std::string& path, const Sequence& take, const std::vector<std::string>& channels) {
  const CsvImportResult r = import_csv(path, channels, unshifted());
  require_every_channel(r, path, "noisy track");
  if (r.sequence.frames() != take.frames())
    fail("{}: {} frames, expected {} (one row per frame of the take)", path, r.sequence.frames(), take.frames());
  return r.sequence.clean;
}

int viseme_class(std::string_view cell, const std::string& where) {
  int v = -1;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (ec == std::errc() && end == cell.data() + cell.size() && v >= 0 && v < kNumVisemes) return v;
  for (int c = 0; c < kNumVisemes; ++c)
    if (csv_lower(cell) == csv_lower(synth::viseme_name(c))) return c;
  fail("{}: viseme '{}', expected a class 0..{} or a name of Table 6.1 (sil, AA+AE+AY, M+B+P, ...)", where, cell,
       kNumVisemes - 1);
}

Tensor visemes_from(const std::string& path, std::int64_t frames) {
  CsvLines csv(path);
  const std::ptrdiff_t fc = csv.column("frame"), vc = csv.column("viseme");
  if (fc < 0 || vc < 0) fail("{}:{}: header has no 'frame' and 'viseme' columns, expected frame,viseme", path, csv.reader.line());
  std::vector<int> classes(static_cast<std::size_t>(frames), kVisemeSil);
  std::int64_t previous = -1;
  std::string line;
  while (csv.reader.next(line)) {
    if (blank_csv_line(line)) continue;
    const std::string where = fmt::format("{}:{}", path, csv.reader.line());
    const std::vector<std::string> cells = csv.split(line);
    if (cells.size() != csv.names.size()) fail("{}: {} cells, expected {} as the header", where, cells.size(), csv.names.size());
    const std::string& fcell = cells[static_cast<std::size_t>(fc)];
    std::int64_t f = -1;
    const auto [end, ec] = std::from_chars(fcell.data(), fcell.data() + fcell.size(), f);
    if (ec != std::errc() || end != fcell.data() + fcell.size() || f <= previous || f >= frames)
      fail("{}: frame '{}', expected an integer in {}..{} (rows in increasing frames)", where, fcell, previous + 1, frames - 1);
    std::fill(classes.begin() + f, classes.end(), viseme_class(cells[static_cast<std::size_t>(vc)], where));
    previous = f;
  }
  if (previous < 0) fail("{}: no rows, expected frame,viseme rows", path);
  return viseme_guidance(classes);
}

}  // namespace

Tensor read_inpaint_guidance(InpaintGuide guide, const InpaintGuidanceFiles& files, const Sequence& take,
                             const std::vector<std::string>& channels, const std::string& model_path) {
  const std::pair<const char*, const std::string*> given[] = {
      {"keyframes", &files.keyframes}, {"noisy", &files.noisy}, {"visemes", &files.visemes}};
  const char* name = inpaint_guide_name(guide);
  for (const auto& [kind, file] : given)
    if (!file->empty() && std::strcmp(kind, name) != 0)
      fail("--{} {}: {} was trained with {} guidance, so it reads {}", kind, *file, model_path, name,
           guide == InpaintGuide::none ? std::string("no guidance file")
                                       : fmt::format("--{} (or a dataset's own track)", name));
  switch (guide) {
    case InpaintGuide::none: return Tensor();
    case InpaintGuide::keyframes:
      if (files.keyframes.empty()) fail("{} was trained with keyframe guidance: give --keyframes K.csv", model_path);
      return keyframes_from(files.keyframes, take, channels);
    case InpaintGuide::noisy:
      if (!files.noisy.empty()) return noisy_from(files.noisy, take, channels);
      if (!take.noisy.defined()) fail("{} was trained with noisy guidance: give --noisy N.csv (the take has no noisy track)", model_path);
      return take.noisy;
    case InpaintGuide::visemes:
      if (!files.visemes.empty()) return visemes_from(files.visemes, take.frames());
      if (take.visemes.empty()) fail("{} was trained with viseme guidance: give --visemes V.csv (the take has no visemes)", model_path);
      return viseme_guidance(std::vector<int>(take.visemes.begin(), take.visemes.end()));
    case InpaintGuide::controls: break;
  }
  fail("{} was trained with controls guidance (Table 6.4, mograd eval inpaint); mograd inpaint fills from keyframes, "
       "a noisy track, visemes or nothing", model_path);
}

}  // namespace mograd
