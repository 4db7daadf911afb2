#pragma once
// How far a corpus's motion is from real captures (`mograd eval corpus`): statistics that
// tell tracker output and real faces apart from synthetic ones, computed the same way on a
// corpus's clean and noisy tracks and on a user's takes, and a verdict per statistic: is the
// corpus's value inside the spread of the real takes?
//
// Every take is first resampled to kRealismHz by linear interpolation (split where frames
// are missing for more than kRealismMaxGapSeconds), so that takes captured at 30, 60 or
// varying rates are measured on one grid: a speed or a spectrum depends on the rate it is
// sampled at.
//
// The statistics (docs/corpus-realism.md gives the reasoning behind each):
//   blinks     an eyeBlink channel rising above 0.5 (re-armed below 0.35): rate per minute
//              per eye; duration = full width at half height above the 0.5 s before it;
//              depth = its peak
//   speeds     |central difference| per second of jawOpen and of the mouth* channels
//              (pooled): p50, p90, p99
//   stillness  the share of frames on which no lower-face channel (jawOpen, mouth*) moves
//              faster than kStillSpeed per second
//   spectra    Welch power spectra (Hann window of kSpectrumSegment frames, half overlap):
//              the slope of log power against log frequency over [1, 10] Hz and the share of
//              power below 2 Hz, 2-6 Hz and above 6 Hz, per channel and as the median over
//              the channels that move in the real takes
//   levels     each channel's mean value, and the medians over the channels of the mean
//              and of the 90th percentile: how far shapes are held on
//   coupling   the RMS difference between the channel-correlation matrices of the corpus
//              and of the real takes, over channels both have and the real takes move
//
// The real spread is the range of values that takes of kRealismSampleSeconds of the same
// faces would show: a moving-block bootstrap over the real takes (blocks of
// kRealismBlockSeconds drawn with replacement until a resample is that long, or as long as
// all the real takes when they are shorter). A statistic is inside when the corpus's value
// lies within the 2.5-97.5 % range of the resamples' values; the correlation distance, when
// the corpus's matrix is no further from the real one than the resamples' own 97.5 %
// distance. Blinks are rare events, so a blink rate's spread also covers the 95 % Poisson
// (Garwood) interval of the real takes' count, and blink durations and depths get no spread
// (n/a) from fewer than kMinRealBlinks blinks. A spread drawn from one person's capture knows nothing of how other people
// differ, so it is narrow for a corpus of many: a verdict "outside" by a hair says less
// than one far outside. One short capture gives a wide spread: that is what it can tell.
#include <cstdint>
#include <string>
#include <vector>

#include "train/data/sequence.h"

namespace mograd {

inline constexpr double kRealismHz = 30.0;
inline constexpr double kRealismMaxGapSeconds = 0.2;
inline constexpr double kRealismBlockSeconds = 4.0;
inline constexpr double kRealismSampleSeconds = 60.0;
inline constexpr double kBlinkOn = 0.5, kBlinkRearm = 0.35;
inline constexpr std::int64_t kMinRealBlinks = 5;  // for a spread of blink durations and depths
inline constexpr double kStillSpeed = 0.1;  // weight units per second
inline constexpr std::int64_t kSpectrumSegment = 64;

// Takes on the kRealismHz grid: values[take][channel][frame].
struct MotionSet {
  std::vector<std::string> channels;
  std::vector<std::vector<std::vector<float>>> takes;
  double minutes() const;
};

// The clean (or noisy) tracks of a dataset's sequences; sequences without a noisy track are
// left out of the noisy set.
MotionSet motion_of_dataset(const Dataset& dataset, bool noisy);
// One take: time [T] float64 seconds, values [T, C] float32.
MotionSet motion_of_take(const Tensor& time, const Tensor& values, const std::vector<std::string>& channels);
// The takes of `b` appended to `a` (channels must match).
void append_motion(MotionSet& a, const MotionSet& b);

// One named statistic's value, NaN when the set has nothing to measure it on (no blinks,
// no jawOpen channel).
struct RealismValue {
  std::string name;  // "blinks_per_minute_left", "jaw_speed_p50", "slope_jawOpen", ...
  double value = 0.0;
};

// Every statistic but the correlation distance, in a fixed order (the same for any set
// given the same `spectral_channels`): the channels whose per-channel spectra are reported
// and whose median is taken (empty: all of the set's; one the set lacks gives NaN).
std::vector<RealismValue> realism_statistics(const MotionSet& set, const std::vector<std::string>& spectral_channels);

// The channel-correlation matrix over `channels` (pooled frames; a constant channel
// correlates 0 with the others) and the RMS of the off-diagonal differences of two.
std::vector<double> correlation_matrix(const MotionSet& set, const std::vector<std::string>& channels);
double correlation_distance(const std::vector<double>& a, const std::vector<double>& b);

// Channels whose standard deviation over the set exceeds `min_std`.
std::vector<std::string> moving_channels(const MotionSet& set, double min_std = 0.01);

struct RealismSpread {
  std::string name;
  double lo = 0.0, hi = 0.0;  // 2.5 % and 97.5 % of the bootstrap values (NaN: none)
};

// The bootstrap spread of every statistic of realism_statistics and, last, of
// "correlation_distance" (lo = 0). Deterministic for a seed.
std::vector<RealismSpread> realism_spread(const MotionSet& real, const std::vector<std::string>& spectral_channels,
                                          const std::vector<std::string>& correlation_channels, int resamples = 200,
                                          std::uint64_t seed = 1);

// none: the real takes measure it and the corpus has none of it (no blink to time);
// unmeasured: the real takes give it no spread.
enum class RealismVerdict { inside, below, above, none, unmeasured };
const char* realism_verdict_name(RealismVerdict v);  // "inside", "below", "above", "none", "n/a"
RealismVerdict judge(double value, const RealismSpread& spread);

// What `mograd eval corpus` reports: the real takes' own values, the corpus tracks' values
// and verdicts, row by row.
struct RealismRow {
  std::string name;
  std::vector<double> real;  // one per real capture
  RealismSpread spread;
  double clean = 0.0, noisy = 0.0;  // NaN when the corpus has no such track
  RealismVerdict clean_verdict = RealismVerdict::unmeasured, noisy_verdict = RealismVerdict::unmeasured;
};

// The grid every value of a set lies on: 1/n for the first n of kCaptureGrids that fits all
// of them (within kGridTolerance of a step: resampling a take whose time stamps were written
// to the microsecond mixes in a little of the next frame), 0 when none does. A capture stored in 8 bits
// (Face Cap's glTF export: n = 255) holds still between steps of 1/255, so its speeds and
// stillness are read through that grid; a corpus is measured through the same one.
inline constexpr int kCaptureGrids[] = {255, 1023, 4095, 65535};
inline constexpr double kGridTolerance = 0.02;
double value_quantum(const MotionSet& set);
// The set with every value rounded to the nearest multiple of `quantum` (> 0).
MotionSet quantized(MotionSet set, double quantum);

struct RealismReport {
  std::vector<std::string> captures;           // the real takes' names
  // The grid the real takes share (value_quantum), 0 if none: the corpus's tracks were
  // rounded to it before they were measured.
  double quantum = 0.0;
  std::vector<std::string> spectral_channels;  // the channels measured per channel
  std::vector<RealismRow> rows;
  std::int64_t inside(bool noisy) const;    // rows judged inside
  std::int64_t measured(bool noisy) const;  // rows with a verdict
};

// `clean`, `noisy`: the corpus's two tracks (noisy may have no takes); `captures`: the
// real takes, one MotionSet per capture, on the corpus's channels. When every capture's
// values lie on one grid (value_quantum), the corpus is rounded to it first: a speed of
// less than a step is no speed in the captures, and must be none in the corpus either.
RealismReport compare_realism(const MotionSet& clean, const MotionSet& noisy, const std::vector<MotionSet>& captures,
                              const std::vector<std::string>& capture_names, int resamples = 200, std::uint64_t seed = 1);

// Welch power spectrum of one channel over a set (the mean over every segment of every
// take): frequencies (Hz) and power, bins 1 .. kSpectrumSegment/2. Empty when no take is
// long enough.
struct Spectrum {
  std::vector<double> hz, power;
};
Spectrum channel_spectrum(const MotionSet& set, std::int64_t channel);

// The blinks found on one channel of one take: duration (s) and peak.
struct Blink {
  double duration = 0.0, depth = 0.0;
};
std::vector<Blink> find_blinks(const std::vector<float>& x);
// Every blink of both eyes over a set (none without eyeBlink channels).
std::vector<Blink> blinks_of(const MotionSet& set);
// |central difference| per second of one channel over a set, frame by frame (empty when the
// set lacks it).
std::vector<double> speeds_of(const MotionSet& set, const std::string& channel);

}  // namespace mograd
