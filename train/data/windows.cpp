#include "train/data/windows.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "tensor/error.h"

namespace mograd {
namespace {

// The sequence's time stamps, or i / fps when it has none.
std::vector<double> time_stamps(const Sequence& s) {
  if (s.time.defined()) return s.time.to_vector();
  if (!(s.fps > 0)) fail("[windows] sequence '{}' has neither time stamps nor fps", s.id);
  std::vector<double> t(static_cast<std::size_t>(s.frames()));
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i) / s.fps;
  return t;
}

}  // namespace

std::int64_t window_hop(std::int64_t length, double overlap) {
  if (length <= 0) fail("[windows] window length must be positive, got {}", length);
  if (!(overlap >= 0.0 && overlap < 1.0)) fail("[windows] overlap must be in [0, 1), got {}", overlap);
  return std::max<std::int64_t>(1, std::llround(static_cast<double>(length) * (1.0 - overlap)));
}

std::vector<Window> make_windows(const std::vector<Sequence>& sequences, std::int64_t length, double overlap) {
  const std::int64_t hop = window_hop(length, overlap);
  std::vector<Window> out;
  for (std::size_t i = 0; i < sequences.size(); ++i)
    for (std::int64_t start = 0; start + length <= sequences[i].frames(); start += hop) out.push_back({i, start});
  return out;
}

std::vector<Window> make_padded_windows(const std::vector<Sequence>& sequences, std::int64_t length, double overlap) {
  std::vector<Window> out = make_windows(sequences, length, overlap);
  for (std::size_t i = 0; i < sequences.size(); ++i)
    if (sequences[i].frames() > 0 && sequences[i].frames() < length) out.push_back({i, 0});
  return out;
}

std::int64_t real_frames(const std::vector<Sequence>& sequences, const Window& window, std::int64_t length) {
  return std::min(length, sequences.at(window.sequence).frames() - window.start);
}

std::int64_t padded_frame(const Window& window, std::int64_t k, std::int64_t real) {
  return window.start + std::min(k, real - 1);
}

Tensor real_frame_mask(const std::vector<Sequence>& sequences, std::span<const Window> windows, std::int64_t length) {
  const bool padded = std::any_of(windows.begin(), windows.end(),
                                  [&](const Window& w) { return real_frames(sequences, w, length) < length; });
  if (!padded) return {};
  Tensor valid = Tensor::zeros(Shape{static_cast<std::int64_t>(windows.size()), length, 1});
  for (std::size_t i = 0; i < windows.size(); ++i)
    std::fill_n(valid.data<float>() + static_cast<std::int64_t>(i) * length, real_frames(sequences, windows[i], length), 1.0f);
  return valid;
}

void shuffle_windows(std::vector<Window>& windows, Generator& gen) {
  for (std::size_t i = windows.size(); i > 1; --i) std::swap(windows[i - 1], windows[gen.below(i)]);
}

Tensor frame_deltas(const Sequence& s) {
  const std::int64_t n = s.frames();
  Tensor dt = Tensor::empty(Shape{n}, Dtype::f64);
  if (n == 0) return dt;
  double* d = dt.data<double>();
  if (n == 1) {
    d[0] = s.fps > 0 ? 1.0 / s.fps : 0.0;
    return dt;
  }
  std::vector<double> t = time_stamps(s);
  for (std::int64_t i = 0; i + 1 < n; ++i) d[i] = t[i + 1] - t[i];
  d[n - 1] = d[n - 2];
  return dt;
}

Batch make_batch(const std::vector<Sequence>& sequences, std::span<const Window> windows, std::int64_t length) {
  if (windows.empty()) fail("[make_batch] no windows");
  if (length <= 0) fail("[make_batch] window length must be positive, got {}", length);
  const auto b = static_cast<std::int64_t>(windows.size());
  std::int64_t c = -1;
  bool noisy = true, visemes = true;
  for (const Window& w : windows) {
    if (w.sequence >= sequences.size()) fail("[make_batch] window names sequence {} of {}", w.sequence, sequences.size());
    const Sequence& s = sequences[w.sequence];
    // Only a short sequence's one window may run past the end (make_padded_windows).
    if (w.start < 0 || s.frames() < 1 || (w.start + length > s.frames() && (w.start > 0 || s.frames() >= length)))
      fail("[make_batch] window [{}, {}) is outside sequence '{}' ({} frames)", w.start, w.start + length, s.id, s.frames());
    const std::int64_t sc = s.clean.shape()[1];
    if (c >= 0 && sc != c) fail("[make_batch] sequence '{}' has {} channels, the batch {}", s.id, sc, c);
    c = sc;
    noisy = noisy && s.noisy.defined();
    visemes = visemes && !s.visemes.empty();
  }
  Batch out;
  out.windows.assign(windows.begin(), windows.end());
  out.clean = Tensor::empty(Shape{b, length, c});
  out.dt = Tensor::empty(Shape{b, length, 1});
  if (noisy) out.noisy = Tensor::empty(Shape{b, length, c});
  if (visemes) out.visemes = Tensor::empty(Shape{b, length});
  out.valid = real_frame_mask(sequences, windows, length);
  for (std::int64_t i = 0; i < b; ++i) {
    const Window& w = windows[static_cast<std::size_t>(i)];
    const Sequence& s = sequences[w.sequence];
    const std::int64_t real = real_frames(sequences, w, length);
    auto frame = [&](std::int64_t k) { return padded_frame(w, k, real); };
    auto copy_rows = [&](const Tensor& src, Tensor& dst) {
      Tensor rows = src.dtype() == Dtype::f32 ? src : src.to(Dtype::f32);
      float* to = dst.data<float>() + i * length * c;
      std::memcpy(to, rows.data<float>() + w.start * c, static_cast<std::size_t>(real * c) * sizeof(float));
      for (std::int64_t k = real; k < length; ++k) std::memcpy(to + k * c, to + (real - 1) * c, static_cast<std::size_t>(c) * sizeof(float));
    };
    copy_rows(s.clean, out.clean);
    if (noisy) copy_rows(s.noisy, out.noisy);
    // Δt over the window only (frame_deltas of the whole sequence per window would cost O(T)).
    const std::int64_t n = s.frames();
    Tensor times = s.time.defined() && s.time.dtype() != Dtype::f64 ? s.time.to(Dtype::f64) : s.time;
    auto delta = [&](std::int64_t f) {
      if (n == 1 || !times.defined()) return s.fps > 0 ? 1.0 / s.fps : 0.0;
      const std::int64_t m = std::min(f, n - 2);
      return times.data<double>()[m + 1] - times.data<double>()[m];
    };
    for (std::int64_t k = 0; k < length; ++k) {
      out.dt.data<float>()[i * length + k] = static_cast<float>(delta(frame(k)));
      if (visemes) out.visemes.data<float>()[i * length + k] = s.visemes[static_cast<std::size_t>(frame(k))];
    }
  }
  return out;
}

std::vector<std::span<const Window>> batch_ranges(const std::vector<Window>& windows, std::size_t batch_size,
                                                  bool drop_last) {
  if (batch_size == 0) fail("[batch_ranges] batch size must be positive");
  std::vector<std::span<const Window>> out;
  for (std::size_t i = 0; i < windows.size(); i += batch_size) {
    std::size_t n = std::min(batch_size, windows.size() - i);
    if (n < batch_size && drop_last) break;
    out.emplace_back(windows.data() + i, n);
  }
  return out;
}

std::vector<Sequence> select_split(const std::vector<Sequence>& sequences, const std::string& split) {
  if (split != "train" && split != "val" && split != "test")
    fail("[select_split] split must be train, val or test, got '{}'", split);
  std::vector<Sequence> out;
  for (const Sequence& s : sequences)
    if (s.split == split) out.push_back(s);
  return out;
}

std::vector<std::string> subjects(const std::vector<Sequence>& sequences) {
  std::set<std::string> names;
  for (const Sequence& s : sequences) names.insert(s.subject);
  return {names.begin(), names.end()};
}

SubjectSplit leave_one_subject_out(const std::vector<Sequence>& sequences, const std::string& subject) {
  SubjectSplit out;
  for (const Sequence& s : sequences) (s.subject == subject ? out.test : out.train).push_back(s);
  if (out.test.empty()) fail("[leave_one_subject_out] no sequence of subject '{}'", subject);
  return out;
}

Sequence resample(const Sequence& s, double fps) {
  if (!(fps > 0) || !std::isfinite(fps)) fail("[resample] target fps must be positive, got {}", fps);
  const std::int64_t n = s.frames();
  if (n == 0) fail("[resample] sequence '{}' has no frames", s.id);
  const std::vector<double> t = time_stamps(s);
  const double t0 = t.front(), span = t.back() - t0;
  const auto m = static_cast<std::int64_t>(std::floor(span * fps + 1e-6)) + 1;
  const std::int64_t c = s.clean.shape()[1];

  Sequence out;
  out.id = s.id;
  out.subject = s.subject;
  out.split = s.split;
  out.group = s.group;
  out.fps = fps;
  out.time = Tensor::empty(Shape{m}, Dtype::f64);
  out.clean = Tensor::empty(Shape{m, c});
  Tensor clean = s.clean.to(Dtype::f32), noisy;
  if (s.noisy.defined()) {
    noisy = s.noisy.to(Dtype::f32);
    out.noisy = Tensor::empty(Shape{m, c});
  }
  if (!s.visemes.empty()) out.visemes.resize(static_cast<std::size_t>(m));

  std::size_t j = 0;  // t[j] <= tk < t[j + 1]
  for (std::int64_t k = 0; k < m; ++k) {
    const double tk = std::min(t0 + static_cast<double>(k) / fps, t.back());
    out.time.data<double>()[k] = t0 + static_cast<double>(k) / fps;
    while (j + 2 < t.size() && t[j + 1] <= tk) ++j;
    const std::size_t j1 = std::min(j + 1, t.size() - 1);
    const double a = j1 == j ? 0.0 : std::clamp((tk - t[j]) / (t[j1] - t[j]), 0.0, 1.0);
    auto lerp = [&](const Tensor& src, Tensor& dst) {
      const float* r0 = src.data<float>() + static_cast<std::int64_t>(j) * c;
      const float* r1 = src.data<float>() + static_cast<std::int64_t>(j1) * c;
      float* o = dst.data<float>() + k * c;
      for (std::int64_t ch = 0; ch < c; ++ch) o[ch] = static_cast<float>((1.0 - a) * r0[ch] + a * r1[ch]);
    };
    lerp(clean, out.clean);
    if (noisy.defined()) lerp(noisy, out.noisy);
    if (!s.visemes.empty()) out.visemes[static_cast<std::size_t>(k)] = s.visemes[a <= 0.5 ? j : j1];
  }
  return out;
}

}  // namespace mograd
