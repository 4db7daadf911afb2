#include "train/eval/realism.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <random>
#include <utility>

#include "tensor/error.h"

namespace mograd {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Take = std::vector<std::vector<float>>;  // [channel][frame]

std::int64_t frames_of(const Take& take) { return take.empty() ? 0 : static_cast<std::int64_t>(take[0].size()); }

std::int64_t index_of(const std::vector<std::string>& channels, const std::string& name) {
  auto it = std::find(channels.begin(), channels.end(), name);
  return it == channels.end() ? -1 : it - channels.begin();
}

bool is_lower_face(const std::string& channel) { return channel == "jawOpen" || channel.starts_with("mouth"); }

// q-quantile by linear interpolation between order statistics (NaN when empty).
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double median(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  return quantile(std::move(v), 0.5);
}

// Takes of a uniform kRealismHz grid from one [T] time / [T, C] value pair, cut where the
// time stamps jump by more than kRealismMaxGapSeconds.
void resample_into(const double* t, const float* x, std::int64_t T, std::int64_t C, std::vector<Take>& out) {
  const double step = 1.0 / kRealismHz;
  std::int64_t begin = 0;
  while (begin < T) {
    std::int64_t end = begin + 1;
    while (end < T && t[end] - t[end - 1] <= kRealismMaxGapSeconds) ++end;
    const std::int64_t n = static_cast<std::int64_t>(std::floor((t[end - 1] - t[begin]) / step + 1e-9)) + 1;
    if (n >= 3) {
      Take take(static_cast<std::size_t>(C), std::vector<float>(static_cast<std::size_t>(n)));
      std::int64_t j = begin;
      for (std::int64_t i = 0; i < n; ++i) {
        const double ti = t[begin] + static_cast<double>(i) * step;
        while (j + 1 < end - 1 && t[j + 1] <= ti) ++j;
        const std::int64_t k = std::min(j + 1, end - 1);
        const double span = t[k] - t[j];
        const double f = span > 0 ? std::clamp((ti - t[j]) / span, 0.0, 1.0) : 0.0;
        for (std::int64_t c = 0; c < C; ++c)
          take[c][i] = static_cast<float>(x[j * C + c] * (1 - f) + x[k * C + c] * f);
      }
      out.push_back(std::move(take));
    }
    begin = end;
  }
}

std::vector<double> speeds(const std::vector<float>& x) {
  std::vector<double> v;
  for (std::size_t i = 1; i + 1 < x.size(); ++i) v.push_back(std::abs(x[i + 1] - x[i - 1]) * kRealismHz / 2.0);
  return v;
}

// The DFT's cosines and sines for kSpectrumSegment points, bins 1 .. N/2.
struct DftTable {
  std::vector<double> cos, sin, window;
  DftTable() {
    const std::int64_t N = kSpectrumSegment;
    for (std::int64_t i = 0; i < N; ++i) window.push_back(0.5 - 0.5 * std::cos(2 * std::numbers::pi * i / N));
    for (std::int64_t k = 1; k <= N / 2; ++k)
      for (std::int64_t i = 0; i < N; ++i) {
        const double a = 2 * std::numbers::pi * static_cast<double>(k * i % N) / N;
        cos.push_back(std::cos(a));
        sin.push_back(std::sin(a));
      }
  }
};

// Power spectrum of every segment of one channel, summed into `power` (kSpectrumSegment/2
// bins, DC left out); returns the number of segments.
std::int64_t add_segment_spectra(const std::vector<float>& x, std::vector<double>& power) {
  static const DftTable dft;
  const std::int64_t N = kSpectrumSegment, hop = N / 2, n = static_cast<std::int64_t>(x.size());
  std::vector<double> seg(N);
  std::int64_t segments = 0;
  for (std::int64_t s = 0; s + N <= n; s += hop) {
    double mean = 0;
    for (std::int64_t i = 0; i < N; ++i) mean += x[s + i];
    mean /= N;
    for (std::int64_t i = 0; i < N; ++i) seg[i] = (x[s + i] - mean) * dft.window[i];
    for (std::int64_t k = 0; k < N / 2; ++k) {
      double re = 0, im = 0;
      for (std::int64_t i = 0; i < N; ++i) re += seg[i] * dft.cos[k * N + i], im -= seg[i] * dft.sin[k * N + i];
      power[k] += re * re + im * im;
    }
    ++segments;
  }
  return segments;
}

struct SpectralSummary {
  double slope = kNaN, low = kNaN, mid = kNaN, high = kNaN;
};

SpectralSummary summarise(const Spectrum& s) {
  SpectralSummary out;
  if (s.hz.empty()) return out;
  double total = 0, low = 0, mid = 0, high = 0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t k = 0; k < s.hz.size(); ++k) {
    const double f = s.hz[k], p = s.power[k];
    total += p;
    (f < 2.0 ? low : f < 6.0 ? mid : high) += p;
    if (f >= 1.0 && f <= 10.0 && p > 0) {
      const double lx = std::log10(f), ly = std::log10(p);
      sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly, ++n;
    }
  }
  if (total <= 0) return out;  // a channel that does not move has no spectrum to speak of
  out.low = low / total, out.mid = mid / total, out.high = high / total;
  if (n >= 3) out.slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return out;
}

// The chi-square distribution's p-quantile with nu degrees of freedom: exact for nu = 2
// (an exponential), Wilson-Hilferty's cube-root normal approximation otherwise (within 1 %
// of the exact value for nu >= 2 at the 2.5 % and 97.5 % points used here).
double chi_square_quantile(double p, double nu) {
  if (nu == 2) return -2 * std::log(1 - p);
  const double z = p < 0.5 ? -1.959963984540054 : 1.959963984540054;  // only the 95 % pair is asked for
  const double a = 2.0 / (9.0 * nu);
  return nu * std::pow(std::max(0.0, 1 - a + z * std::sqrt(a)), 3);
}

// Garwood's exact 95 % interval for a Poisson rate: `events` counted over `minutes`.
std::pair<double, double> poisson_rate_interval(double events, double minutes) {
  const double lo = events > 0 ? chi_square_quantile(0.025, 2 * events) / 2 : 0.0;
  const double hi = chi_square_quantile(0.975, 2 * events + 2) / 2;
  return {lo / minutes, hi / minutes};
}

}  // namespace

double MotionSet::minutes() const {
  double frames = 0;
  for (const Take& t : takes) frames += static_cast<double>(frames_of(t));
  return frames / kRealismHz / 60.0;
}

MotionSet motion_of_take(const Tensor& time, const Tensor& values, const std::vector<std::string>& channels) {
  const std::int64_t T = values.shape()[0], C = values.shape()[1];
  if (static_cast<std::int64_t>(channels.size()) != C) fail("[realism] {} channel names for {} columns", channels.size(), C);
  MotionSet set;
  set.channels = channels;
  resample_into(time.data<double>(), values.data<float>(), T, C, set.takes);
  return set;
}

MotionSet motion_of_dataset(const Dataset& dataset, bool noisy) {
  MotionSet set;
  set.channels = dataset.channels;
  for (const Sequence& s : dataset.sequences) {
    const Tensor& track = noisy ? s.noisy : s.clean;
    if (!track.defined() || s.frames() < 3) continue;
    append_motion(set, motion_of_take(s.time, track, dataset.channels));
  }
  return set;
}

void append_motion(MotionSet& a, const MotionSet& b) {
  if (a.channels.empty() && a.takes.empty()) a.channels = b.channels;
  if (a.channels != b.channels) fail("[realism] appending takes with other channels");
  a.takes.insert(a.takes.end(), b.takes.begin(), b.takes.end());
}

std::vector<Blink> find_blinks(const std::vector<float>& x) {
  std::vector<Blink> blinks;
  const std::int64_t n = static_cast<std::int64_t>(x.size()), before = static_cast<std::int64_t>(0.5 * kRealismHz);
  bool armed = x.empty() || x[0] < kBlinkOn;
  for (std::int64_t i = 1; i < n; ++i) {
    if (!armed) {
      armed = x[i] < kBlinkRearm;
      continue;
    }
    if (!(x[i] >= kBlinkOn && x[i - 1] < kBlinkOn)) continue;
    // The blink runs from here until re-armed; its peak and its half height above the
    // lowest value of the half second before it.
    std::int64_t end = i;
    while (end + 1 < n && x[end + 1] >= kBlinkRearm) ++end;
    std::int64_t peak = i;
    for (std::int64_t j = i; j <= end; ++j)
      if (x[j] > x[peak]) peak = j;
    double base = x[i - 1];
    for (std::int64_t j = std::max<std::int64_t>(0, i - before); j < i; ++j) base = std::min<double>(base, x[j]);
    const double half = 0.5 * (x[peak] + base);
    // Crossings of the half height on either side of the peak, linearly interpolated.
    std::int64_t a = peak, b = peak;
    while (a > 0 && x[a - 1] >= half) --a;
    while (b + 1 < n && x[b + 1] >= half) ++b;
    double rise = a, fall = b;
    if (a > 0) rise = (a - 1) + (half - x[a - 1]) / (x[a] - x[a - 1]);
    if (b + 1 < n) fall = b + (x[b] - half) / (x[b] - x[b + 1]);
    blinks.push_back({(fall - rise) / kRealismHz, x[peak]});
    armed = false;
    i = end;
  }
  return blinks;
}

std::vector<Blink> blinks_of(const MotionSet& set) {
  std::vector<Blink> out;
  for (const char* eye : {"eyeBlinkLeft", "eyeBlinkRight"}) {
    const std::int64_t c = index_of(set.channels, eye);
    if (c < 0) continue;
    for (const Take& t : set.takes)
      for (const Blink& b : find_blinks(t[c])) out.push_back(b);
  }
  return out;
}

std::vector<double> speeds_of(const MotionSet& set, const std::string& channel) {
  std::vector<double> out;
  const std::int64_t c = index_of(set.channels, channel);
  if (c < 0) return out;
  for (const Take& t : set.takes) {
    std::vector<double> v = speeds(t[c]);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

Spectrum channel_spectrum(const MotionSet& set, std::int64_t channel) {
  std::vector<double> power(kSpectrumSegment / 2, 0.0);
  std::int64_t segments = 0;
  for (const Take& t : set.takes) segments += add_segment_spectra(t[channel], power);
  Spectrum s;
  if (segments == 0) return s;
  for (std::int64_t k = 1; k <= kSpectrumSegment / 2; ++k) {
    s.hz.push_back(static_cast<double>(k) * kRealismHz / kSpectrumSegment);
    s.power.push_back(power[k - 1] / static_cast<double>(segments));
  }
  return s;
}

std::vector<RealismValue> realism_statistics(const MotionSet& set, const std::vector<std::string>& spectral_channels) {
  std::vector<RealismValue> out;
  const double minutes = set.minutes();
  // Blinks.
  std::vector<double> durations, depths;
  for (const char* eye : {"Left", "Right"}) {
    const std::int64_t c = index_of(set.channels, std::string("eyeBlink") + eye);
    double count = 0;
    if (c >= 0)
      for (const Take& t : set.takes)
        for (const Blink& b : find_blinks(t[c])) {
          ++count;
          durations.push_back(b.duration);
          depths.push_back(b.depth);
        }
    out.push_back({std::string("blinks_per_minute_") + (eye[0] == 'L' ? "left" : "right"),
                   c >= 0 && minutes > 0 ? count / minutes : kNaN});
  }
  out.push_back({"blink_duration_p50", quantile(durations, 0.5)});
  out.push_back({"blink_duration_p90", quantile(durations, 0.9)});
  out.push_back({"blink_depth_p10", quantile(depths, 0.1)});
  out.push_back({"blink_depth_p50", quantile(depths, 0.5)});
  // Speeds, and stillness over the lower face.
  const std::int64_t jaw = index_of(set.channels, "jawOpen");
  std::vector<double> jaw_speed, mouth_speed;
  std::int64_t still = 0, frames = 0;
  std::vector<std::int64_t> lower;
  for (std::size_t c = 0; c < set.channels.size(); ++c)
    if (is_lower_face(set.channels[c])) lower.push_back(static_cast<std::int64_t>(c));
  for (const Take& t : set.takes) {
    if (jaw >= 0) {
      std::vector<double> v = speeds(t[jaw]);
      jaw_speed.insert(jaw_speed.end(), v.begin(), v.end());
    }
    std::vector<double> fastest(static_cast<std::size_t>(std::max<std::int64_t>(frames_of(t) - 2, 0)), 0.0);
    for (std::int64_t c : lower) {
      std::vector<double> v = speeds(t[c]);
      for (std::size_t i = 0; i < v.size(); ++i) fastest[i] = std::max(fastest[i], v[i]);
      if (set.channels[c] != "jawOpen") mouth_speed.insert(mouth_speed.end(), v.begin(), v.end());
    }
    for (double f : fastest) still += f < kStillSpeed;
    frames += static_cast<std::int64_t>(fastest.size());
  }
  for (double q : {0.5, 0.9, 0.99}) out.push_back({fmt::format("jaw_speed_p{}", static_cast<int>(q * 100)), quantile(jaw_speed, q)});
  for (double q : {0.5, 0.9, 0.99})
    out.push_back({fmt::format("mouth_speed_p{}", static_cast<int>(q * 100)), quantile(mouth_speed, q)});
  out.push_back({"still_share", lower.empty() || frames == 0 ? kNaN : static_cast<double>(still) / static_cast<double>(frames)});
  // Spectra: per channel, then the medians.
  // Levels: how far each shape is held on (a corpus of speech rarely holds a frown).
  std::vector<double> slopes, lows, mids, highs, means, p90s;
  std::vector<RealismValue> per_channel;
  for (const std::string& name : spectral_channels.empty() ? set.channels : spectral_channels) {
    const std::int64_t c = index_of(set.channels, name);
    const SpectralSummary s = c >= 0 ? summarise(channel_spectrum(set, c)) : SpectralSummary{};
    slopes.push_back(s.slope), lows.push_back(s.low), mids.push_back(s.mid), highs.push_back(s.high);
    std::vector<double> level;
    if (c >= 0)
      for (const Take& t : set.takes) level.insert(level.end(), t[c].begin(), t[c].end());
    double mean = kNaN;
    if (!level.empty()) {
      mean = 0;
      for (double v : level) mean += v / static_cast<double>(level.size());
    }
    means.push_back(mean), p90s.push_back(quantile(level, 0.9));
    per_channel.push_back({"slope_" + name, s.slope});
    per_channel.push_back({"power_below_2hz_" + name, s.low});
    per_channel.push_back({"mean_" + name, mean});
  }
  out.push_back({"spectral_slope_median", median(slopes)});
  out.push_back({"power_below_2hz_median", median(lows)});
  out.push_back({"power_2_6hz_median", median(mids)});
  out.push_back({"power_above_6hz_median", median(highs)});
  out.push_back({"level_mean_median", median(means)});
  out.push_back({"level_p90_median", median(p90s)});
  out.insert(out.end(), per_channel.begin(), per_channel.end());
  return out;
}

std::vector<std::string> moving_channels(const MotionSet& set, double min_std) {
  std::vector<std::string> out;
  for (std::size_t c = 0; c < set.channels.size(); ++c) {
    double n = 0, sum = 0, sq = 0;
    for (const Take& t : set.takes)
      for (float v : t[c]) n += 1, sum += v, sq += static_cast<double>(v) * v;
    if (n > 1 && std::sqrt(std::max(0.0, sq / n - (sum / n) * (sum / n))) > min_std) out.push_back(set.channels[c]);
  }
  return out;
}

std::vector<double> correlation_matrix(const MotionSet& set, const std::vector<std::string>& channels) {
  const std::size_t K = channels.size();
  std::vector<std::int64_t> cols;
  for (const std::string& name : channels) cols.push_back(index_of(set.channels, name));
  std::vector<double> mean(K, 0.0), r(K * K, 0.0);
  double n = 0;
  for (const Take& t : set.takes) n += static_cast<double>(frames_of(t));
  if (n < 2) return r;
  for (std::size_t a = 0; a < K; ++a)
    if (cols[a] >= 0)
      for (const Take& t : set.takes)
        for (float v : t[cols[a]]) mean[a] += v / n;
  std::vector<double> cov(K * K, 0.0);
  for (const Take& t : set.takes)
    for (std::int64_t i = 0; i < frames_of(t); ++i)
      for (std::size_t a = 0; a < K; ++a) {
        if (cols[a] < 0) continue;
        const double da = t[cols[a]][i] - mean[a];
        for (std::size_t b = a; b < K; ++b)
          if (cols[b] >= 0) cov[a * K + b] += da * (t[cols[b]][i] - mean[b]);
      }
  for (std::size_t a = 0; a < K; ++a)
    for (std::size_t b = a; b < K; ++b) {
      const double d = std::sqrt(cov[a * K + a] * cov[b * K + b]);
      r[a * K + b] = r[b * K + a] = d > 1e-12 ? cov[a * K + b] / d : (a == b ? 1.0 : 0.0);
    }
  return r;
}

double correlation_distance(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t K = static_cast<std::size_t>(std::llround(std::sqrt(static_cast<double>(a.size()))));
  if (a.size() != b.size() || K < 2) return kNaN;
  double sum = 0;
  for (std::size_t i = 0; i < K; ++i)
    for (std::size_t j = 0; j < K; ++j)
      if (i != j) sum += (a[i * K + j] - b[i * K + j]) * (a[i * K + j] - b[i * K + j]);
  return std::sqrt(sum / static_cast<double>(K * (K - 1)));
}

std::vector<RealismSpread> realism_spread(const MotionSet& real, const std::vector<std::string>& spectral_channels,
                                          const std::vector<std::string>& correlation_channels, int resamples,
                                          std::uint64_t seed) {
  // Every block start of every take (blocks shorter than a take's length are the take).
  const std::int64_t L = static_cast<std::int64_t>(kRealismBlockSeconds * kRealismHz);
  struct Start {
    std::size_t take;
    std::int64_t at, length;
  };
  std::vector<Start> starts;
  std::int64_t total = 0;
  for (std::size_t k = 0; k < real.takes.size(); ++k) {
    const std::int64_t n = frames_of(real.takes[k]);
    total += n;
    const std::int64_t len = std::min(L, n);
    for (std::int64_t s = 0; s + len <= n; ++s) starts.push_back({k, s, len});
  }
  const std::int64_t sample_frames = std::min(total, static_cast<std::int64_t>(kRealismSampleSeconds * kRealismHz));
  const std::vector<RealismValue> names = realism_statistics(real, spectral_channels);
  std::vector<std::vector<double>> values(names.size() + 1);
  const std::vector<double> real_corr = correlation_matrix(real, correlation_channels);
  std::mt19937_64 rng(seed);
  for (int r = 0; r < resamples && !starts.empty(); ++r) {
    MotionSet sample;
    sample.channels = real.channels;
    for (std::int64_t frames = 0; frames < sample_frames;) {
      const Start& s = starts[rng() % starts.size()];
      Take block(real.channels.size());
      for (std::size_t c = 0; c < block.size(); ++c)
        block[c].assign(real.takes[s.take][c].begin() + s.at, real.takes[s.take][c].begin() + s.at + s.length);
      sample.takes.push_back(std::move(block));
      frames += s.length;
    }
    const std::vector<RealismValue> v = realism_statistics(sample, spectral_channels);
    for (std::size_t i = 0; i < names.size(); ++i) values[i].push_back(v[i].value);
    values.back().push_back(correlation_distance(correlation_matrix(sample, correlation_channels), real_corr));
  }
  // Blinks are rare events: a short capture holds few, and a rate's spread is at least the
  // Poisson interval of the count, and their durations and depths need kMinRealBlinks.
  const std::vector<Blink> blinks = blinks_of(real);
  std::vector<RealismSpread> out;
  for (std::size_t i = 0; i <= names.size(); ++i) {
    std::vector<double> v = values[i];
    std::erase_if(v, [](double x) { return !std::isfinite(x); });
    // A statistic most resamples cannot measure (a blink's duration when the takes hold one
    // blink) has no spread.
    const bool enough = v.size() * 2 >= values[i].size() && !v.empty();
    RealismSpread s{i < names.size() ? names[i].name : "correlation_distance", kNaN, kNaN};
    if (enough) s.lo = i < names.size() ? quantile(v, 0.025) : 0.0, s.hi = quantile(v, 0.975);
    if (s.name.starts_with("blinks_per_minute_") && std::isfinite(names[i].value)) {
      const auto [lo, hi] = poisson_rate_interval(names[i].value * real.minutes(), real.minutes());
      s.lo = std::isfinite(s.lo) ? std::min(s.lo, lo) : lo;
      s.hi = std::isfinite(s.hi) ? std::max(s.hi, hi) : hi;
    }
    if ((s.name.starts_with("blink_duration") || s.name.starts_with("blink_depth")) &&
        static_cast<std::int64_t>(blinks.size()) < kMinRealBlinks)
      s.lo = s.hi = kNaN;
    out.push_back(s);
  }
  return out;
}

const char* realism_verdict_name(RealismVerdict v) {
  switch (v) {
    case RealismVerdict::inside: return "inside";
    case RealismVerdict::below: return "below";
    case RealismVerdict::above: return "above";
    case RealismVerdict::none: return "none";
    case RealismVerdict::unmeasured: break;
  }
  return "n/a";
}

RealismVerdict judge(double value, const RealismSpread& spread) {
  if (!std::isfinite(spread.lo) || !std::isfinite(spread.hi)) return RealismVerdict::unmeasured;
  // What the real takes have and the corpus has none of (a blink's duration without blinks).
  if (!std::isfinite(value)) return RealismVerdict::none;
  // A hair of slack for values the resamples hit exactly (a share of 0 or 1).
  const double slack = 1e-9 * std::max(1.0, std::abs(value));
  if (value < spread.lo - slack) return RealismVerdict::below;
  if (value > spread.hi + slack) return RealismVerdict::above;
  return RealismVerdict::inside;
}

std::int64_t RealismReport::inside(bool noisy) const {
  std::int64_t n = 0;
  for (const RealismRow& r : rows) n += (noisy ? r.noisy_verdict : r.clean_verdict) == RealismVerdict::inside;
  return n;
}

std::int64_t RealismReport::measured(bool noisy) const {
  std::int64_t n = 0;
  for (const RealismRow& r : rows) n += (noisy ? r.noisy_verdict : r.clean_verdict) != RealismVerdict::unmeasured;
  return n;
}

double value_quantum(const MotionSet& set) {
  const auto fits = [&](int n) {
    for (const Take& take : set.takes)
      for (const std::vector<float>& channel : take)
        for (const float v : channel) {
          const double steps = static_cast<double>(v) * n;
          if (std::abs(steps - std::round(steps)) > kGridTolerance) return false;
        }
    return true;
  };
  for (const int n : kCaptureGrids)
    if (fits(n)) return 1.0 / n;
  return 0.0;
}

MotionSet quantized(MotionSet set, double quantum) {
  for (Take& take : set.takes)
    for (std::vector<float>& channel : take)
      for (float& v : channel) v = static_cast<float>(std::round(v / quantum) * quantum);
  return set;
}

RealismReport compare_realism(const MotionSet& clean_track, const MotionSet& noisy_track,
                              const std::vector<MotionSet>& captured, const std::vector<std::string>& capture_names,
                              int resamples, std::uint64_t seed) {
  if (captured.empty()) fail("[realism] no real capture to compare with");
  MotionSet real;
  for (const MotionSet& c : captured) append_motion(real, c);
  if (real.takes.empty()) fail("[realism] the real captures hold no take of 3 frames or more at {} Hz", kRealismHz);
  RealismReport report;
  report.captures = capture_names;
  // On a grid, everything is measured on it: the corpus rounded to it, and the captures
  // snapped back to it (resampling their rounded time stamps left them a hair off).
  report.quantum = value_quantum(real);
  const bool grid = report.quantum > 0;
  // The corpus's tracks are copied only when they are rounded (they can be hours long).
  const MotionSet clean_on_grid = grid ? quantized(clean_track, report.quantum) : MotionSet{};
  const MotionSet noisy_on_grid = grid ? quantized(noisy_track, report.quantum) : MotionSet{};
  const MotionSet& clean = grid ? clean_on_grid : clean_track;
  const MotionSet& noisy = grid ? noisy_on_grid : noisy_track;
  std::vector<MotionSet> captures;
  for (const MotionSet& c : captured) captures.push_back(grid ? quantized(c, report.quantum) : c);
  if (grid) real = quantized(std::move(real), report.quantum);
  // Spectra and correlations on the channels the real takes move (a channel a capture holds
  // at 0, or lacks, says nothing of its motion).
  report.spectral_channels = moving_channels(real);
  const std::vector<std::string>& moving = report.spectral_channels;
  if (moving.empty()) fail("[realism] none of the corpus's channels moves in the real captures");
  const std::vector<RealismSpread> spread = realism_spread(real, moving, moving, resamples, seed);
  std::vector<std::vector<RealismValue>> per_capture;
  for (const MotionSet& c : captures) per_capture.push_back(realism_statistics(c, moving));
  const std::vector<RealismValue> c_stats = realism_statistics(clean, moving);
  const bool has_noisy = !noisy.takes.empty();
  const std::vector<RealismValue> n_stats = has_noisy ? realism_statistics(noisy, moving) : std::vector<RealismValue>{};
  for (std::size_t i = 0; i + 1 < spread.size(); ++i) {
    RealismRow row;
    row.name = spread[i].name;
    for (const auto& p : per_capture) row.real.push_back(p[i].value);
    row.spread = spread[i];
    row.clean = c_stats[i].value;
    row.noisy = has_noisy ? n_stats[i].value : kNaN;
    row.clean_verdict = judge(row.clean, row.spread);
    row.noisy_verdict = has_noisy ? judge(row.noisy, row.spread) : RealismVerdict::unmeasured;
    report.rows.push_back(std::move(row));
  }
  RealismRow corr;
  corr.name = "correlation_distance";
  corr.spread = spread.back();
  const std::vector<double> real_corr = correlation_matrix(real, moving);
  for (const MotionSet& c : captures) corr.real.push_back(correlation_distance(correlation_matrix(c, moving), real_corr));
  corr.clean = correlation_distance(correlation_matrix(clean, moving), real_corr);
  corr.noisy = has_noisy ? correlation_distance(correlation_matrix(noisy, moving), real_corr) : kNaN;
  corr.clean_verdict = judge(corr.clean, corr.spread);
  corr.noisy_verdict = has_noisy ? judge(corr.noisy, corr.spread) : RealismVerdict::unmeasured;
  report.rows.push_back(std::move(corr));
  return report;
}

}  // namespace mograd
