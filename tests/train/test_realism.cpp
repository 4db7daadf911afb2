// Realism statistics (train/eval/realism.h) on signals whose answers are known, and the
// verdicts on stand-ins a trivial corpus would be: the mean pose, white noise, and a tracker
// that flattens every blink fail where real-like motion of another seed passes.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "train/eval/realism.h"

namespace mograd {
namespace {

constexpr double kHz = kRealismHz;

MotionSet one_channel(const std::string& name, std::vector<float> x) {
  MotionSet s;
  s.channels = {name};
  s.takes.push_back({std::move(x)});
  return s;
}

// A raised-cosine blink of `width` seconds at its half height, peak `depth`, centred at `at`.
void add_blink(std::vector<float>& x, double at, double width, double depth) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double u = (static_cast<double>(i) / kHz - at) / width;  // half height at |u| = 0.5
    if (std::abs(u) < 1.0) x[i] += static_cast<float>(depth * 0.5 * (1 + std::cos(std::numbers::pi * u)));
  }
}

double stat(const std::vector<RealismValue>& v, const std::string& name) {
  for (const RealismValue& r : v)
    if (r.name == name) return r.value;
  ADD_FAILURE() << "no statistic " << name;
  return 0;
}

TEST(Realism, FindsBlinksWithTheirDurationAndDepth) {
  std::vector<float> x(static_cast<std::size_t>(10 * kHz), 0.05f);
  add_blink(x, 2.0, 0.3, 0.9);
  add_blink(x, 5.0, 0.3, 0.4);  // does not reach 0.5: not a blink
  add_blink(x, 8.0, 0.2, 0.6);
  const std::vector<Blink> b = find_blinks(x);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_NEAR(b[0].duration, 0.3, 1.0 / kHz);
  EXPECT_NEAR(b[0].depth, 0.95, 0.01);
  EXPECT_NEAR(b[1].duration, 0.2, 1.0 / kHz);
  EXPECT_NEAR(b[1].depth, 0.65, 0.01);
}

TEST(Realism, JitterAroundTheThresholdIsOneBlink) {
  std::vector<float> x(static_cast<std::size_t>(4 * kHz), 0.0f);
  for (std::size_t i = 30; i < 40; ++i) x[i] = i % 2 ? 0.52f : 0.48f;
  EXPECT_EQ(find_blinks(x).size(), 1u);
}

TEST(Realism, ResamplesToItsGridAndSplitsAtMissingFrames) {
  // 60 fps, 2 s, a 0.5 s hole at 1 s: two takes of ~30 frames, a ramp kept as a ramp.
  std::vector<double> t, v;
  for (int i = 0; i < 120; ++i) {
    const double ti = i / 60.0;
    if (ti >= 1.0 && ti < 1.5) continue;
    t.push_back(ti);
    v.push_back(ti);
  }
  const auto T = static_cast<std::int64_t>(t.size());
  const MotionSet s = motion_of_take(Tensor::from(t, {T}, Dtype::f64), Tensor::from(v, {T, 1}), {"jawOpen"});
  ASSERT_EQ(s.takes.size(), 2u);
  EXPECT_EQ(s.takes[0][0].size(), 30u);
  for (std::size_t i = 0; i < s.takes[0][0].size(); ++i) EXPECT_NEAR(s.takes[0][0][i], i / kHz, 1e-6);
  EXPECT_NEAR(s.takes[1][0][0], 1.5, 1e-6);
}

TEST(Realism, SpectraPeakAtTheToneAndFallOffLikeTheirProcess) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  const std::size_t N = static_cast<std::size_t>(120 * kHz);
  std::vector<float> tone(N), white(N), brown(N);
  double walk = 0;
  for (std::size_t i = 0; i < N; ++i) {
    tone[i] = static_cast<float>(std::sin(2 * std::numbers::pi * 3.0 * i / kHz));
    white[i] = static_cast<float>(n(rng));
    walk += n(rng);
    brown[i] = static_cast<float>(walk);
  }
  const Spectrum sp = channel_spectrum(one_channel("x", tone), 0);
  std::size_t peak = 0;
  for (std::size_t k = 0; k < sp.power.size(); ++k)
    if (sp.power[k] > sp.power[peak]) peak = k;
  EXPECT_NEAR(sp.hz[peak], 3.0, kHz / kSpectrumSegment);
  EXPECT_NEAR(stat(realism_statistics(one_channel("x", white), {}), "slope_x"), 0.0, 0.15);
  EXPECT_NEAR(stat(realism_statistics(one_channel("x", brown), {}), "slope_x"), -2.0, 0.3);
}

// Real-like motion: phrases of syllables at about 4 Hz on the jaw, the mouth following it,
// still pauses between phrases, blinks every ~4 s of 0.15-0.3 s, 8-bit quantised as a
// tracker's output is (`eight_bit`). `flatten`: every blink's depth scaled so that none
// reaches 0.5.
MotionSet real_like(std::uint32_t seed, double seconds, bool flatten = false, bool eight_bit = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const std::size_t N = static_cast<std::size_t>(seconds * kHz);
  std::vector<float> jaw(N, 0.02f), smile(N, 0.1f), funnel(N, 0.0f), left(N, 0.02f), right(N, 0.02f);
  for (double t = 0.5; t < seconds;) {
    const double phrase = 1.0 + 2.0 * u(rng), rate = 3.5 + u(rng);
    for (std::size_t i = static_cast<std::size_t>(t * kHz); i < std::min(N, static_cast<std::size_t>((t + phrase) * kHz)); ++i) {
      const double s = static_cast<double>(i) / kHz - t;
      const double open = 0.25 * (0.6 + 0.4 * std::sin(1.3 * s)) * (0.5 - 0.5 * std::cos(2 * std::numbers::pi * rate * s));
      jaw[i] += static_cast<float>(open * std::min(1.0, 4 * s) * std::min(1.0, 4 * (phrase - s)));
      funnel[i] = static_cast<float>(0.6 * jaw[i] * (0.5 + 0.5 * std::sin(0.7 * s)));
      smile[i] = static_cast<float>(0.1 - 0.2 * jaw[i]);
    }
    t += phrase + 0.5 + u(rng);
  }
  for (double t = 1.0 + 3 * u(rng); t < seconds - 1; t += 1.5 + 5 * u(rng)) {
    const double width = 0.15 + 0.15 * u(rng), depth = flatten ? 0.4 : 0.7 + 0.3 * u(rng);
    add_blink(left, t, width, depth);
    add_blink(right, t + 0.01, width, depth * (0.9 + 0.1 * u(rng)));
  }
  MotionSet s;
  s.channels = {"eyeBlinkLeft", "eyeBlinkRight", "jawOpen", "mouthFunnel", "mouthSmileLeft"};
  s.takes.push_back({left, right, jaw, funnel, smile});
  for (auto& ch : s.takes[0])
    for (float& v : ch) {
      v = std::clamp(v, 0.0f, 1.0f);
      if (eight_bit) v = static_cast<float>(std::round(v * 255.0) / 255.0);
    }
  return s;
}

}  // namespace

// So that a failing verdict reads as its name.
void PrintTo(RealismVerdict v, std::ostream* os) { *os << realism_verdict_name(v); }

namespace {

// Three captures of a minute, as a user would bring several takes.
RealismReport judge_against_real(const MotionSet& corpus) {
  return compare_realism(corpus, MotionSet{}, {real_like(1, 60), real_like(3, 60), real_like(5, 60)},
                         {"take1", "take3", "take5"}, 100, 7);
}

RealismVerdict verdict(const RealismReport& r, const std::string& name) {
  for (const RealismRow& row : r.rows)
    if (row.name == name) return row.clean_verdict;
  ADD_FAILURE() << "no row " << name;
  return RealismVerdict::unmeasured;
}

TEST(Realism, RealLikeMotionOfOtherSeedsIsInsideTheSpread) {
  for (std::uint32_t seed : {2u, 4u, 6u}) {
    const RealismReport r = judge_against_real(real_like(seed, 180));
    EXPECT_GE(r.measured(false), 20);
    EXPECT_GE(r.inside(false), r.measured(false) * 8 / 10) << "seed " << seed;
    for (const char* s : {"blinks_per_minute_left", "blink_depth_p50", "jaw_speed_p50", "still_share", "spectral_slope_median",
                          "level_mean_median"})
      EXPECT_EQ(verdict(r, s), RealismVerdict::inside) << s << ", seed " << seed;
  }
}

TEST(Realism, TheMeanPoseIsOutside) {
  MotionSet mean = real_like(1, 60);
  for (auto& ch : mean.takes[0]) {
    double m = 0;
    for (float v : ch) m += v / static_cast<double>(ch.size());
    std::fill(ch.begin(), ch.end(), static_cast<float>(m));
  }
  const RealismReport r = judge_against_real(mean);
  EXPECT_EQ(verdict(r, "blinks_per_minute_left"), RealismVerdict::below);
  EXPECT_EQ(verdict(r, "blink_duration_p50"), RealismVerdict::none);
  EXPECT_EQ(verdict(r, "jaw_speed_p90"), RealismVerdict::below);
  EXPECT_EQ(verdict(r, "still_share"), RealismVerdict::above);
  EXPECT_LE(r.inside(false), r.measured(false) / 2);
}

// The neutral face (every shape at 0 but a trace of motion): held shapes are missing.
TEST(Realism, TheNeutralFaceHoldsNoShape) {
  MotionSet neutral = real_like(2, 180);
  for (auto& ch : neutral.takes[0])
    for (float& v : ch) v *= 0.05f;
  const RealismReport r = judge_against_real(neutral);
  EXPECT_EQ(verdict(r, "level_mean_median"), RealismVerdict::below);
  EXPECT_EQ(verdict(r, "level_p90_median"), RealismVerdict::below);
  EXPECT_EQ(verdict(r, "blinks_per_minute_left"), RealismVerdict::below);
}

TEST(Realism, WhiteNoiseIsOutside) {
  MotionSet noise = real_like(2, 180);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  for (auto& ch : noise.takes[0])
    for (float& v : ch) v = u(rng);
  const RealismReport r = judge_against_real(noise);
  EXPECT_EQ(verdict(r, "spectral_slope_median"), RealismVerdict::above);  // flat, not falling off
  EXPECT_EQ(verdict(r, "jaw_speed_p50"), RealismVerdict::above);
  EXPECT_EQ(verdict(r, "correlation_distance"), RealismVerdict::above);
}

TEST(Realism, ATrackerThatFlattensBlinksLosesThem) {
  const RealismReport r = judge_against_real(real_like(2, 180, /*flatten=*/true));
  EXPECT_EQ(verdict(r, "blinks_per_minute_left"), RealismVerdict::below);
  EXPECT_EQ(verdict(r, "blinks_per_minute_right"), RealismVerdict::below);
  EXPECT_EQ(verdict(r, "jaw_speed_p50"), RealismVerdict::inside);  // the rest of the motion is real-like
}

TEST(Realism, ABlinkRateSpreadKnowsHowLittleAShortTakeTells) {
  // A minute without a blink: Garwood's 95 % upper bound for a count of 0 is 3.69.
  MotionSet still = real_like(1, 60);
  for (int eye : {0, 1}) std::fill(still.takes[0][eye].begin(), still.takes[0][eye].end(), 0.02f);
  const std::vector<RealismSpread> spread = realism_spread(still, {}, still.channels, 50, 3);
  EXPECT_EQ(spread[0].name, "blinks_per_minute_left");
  EXPECT_NEAR(spread[0].lo, 0.0, 1e-12);
  EXPECT_NEAR(spread[0].hi, 3.689 * 60.0 / (still.minutes() * 60.0), 0.05);
  // No blink to time: durations and depths get no spread.
  EXPECT_TRUE(std::isnan(spread[2].lo));
}

TEST(Realism, CorrelationDistanceIsZeroForTheSameCouplingAndGrowsWithout) {
  const MotionSet a = real_like(1, 60);
  const std::vector<std::string> ch = a.channels;
  EXPECT_NEAR(correlation_distance(correlation_matrix(a, ch), correlation_matrix(a, ch)), 0.0, 1e-12);
  MotionSet shuffled = a;
  std::swap(shuffled.takes[0][2], shuffled.takes[0][0]);  // the jaw's coupling moved to an eyelid
  EXPECT_GT(correlation_distance(correlation_matrix(shuffled, ch), correlation_matrix(a, ch)), 0.2);
}

TEST(Realism, FindsTheGridACaptureIsStoredOn) {
  EXPECT_NEAR(value_quantum(real_like(1, 20)), 1.0 / 255, 1e-15);
  EXPECT_EQ(value_quantum(real_like(1, 20, false, false)), 0.0);
  MotionSet ten_bit = real_like(1, 20, false, false);
  ten_bit = quantized(ten_bit, 1.0 / 1023);
  EXPECT_NEAR(value_quantum(ten_bit), 1.0 / 1023, 1e-15);
  MotionSet one_off = real_like(1, 20);
  one_off.takes[0][2][7] += 0.3f / 255;  // a value between two steps
  EXPECT_EQ(value_quantum(one_off), 0.0);
}

// A corpus that is the very motion an 8-bit capture stored, before it was stored, measures
// as the capture does: read through the capture's grid, its slow drifts and still frames are
// what the capture's are. Measured without the grid, its speeds differ from the capture's.
TEST(Realism, ACorpusIsMeasuredThroughTheGridOfEightBitCaptures) {
  const MotionSet capture = real_like(2, 120), before_storing = real_like(2, 120, false, false);
  const RealismReport r = compare_realism(before_storing, MotionSet{}, {capture}, {"take"}, 50, 3);
  EXPECT_NEAR(r.quantum, 1.0 / 255, 1e-15);
  for (const RealismRow& row : r.rows) {
    if (!std::isfinite(row.real[0])) continue;
    EXPECT_NEAR(row.clean, row.real[0], 1e-6 * std::max(1.0, std::abs(row.real[0]))) << row.name;
  }
  const std::vector<RealismValue> raw = realism_statistics(before_storing, r.spectral_channels),
                                  stored = realism_statistics(capture, r.spectral_channels);
  EXPECT_NE(stat(raw, "mouth_speed_p50"), stat(stored, "mouth_speed_p50"));
  // A continuous capture has no grid, and the corpus is measured as it is.
  EXPECT_EQ(compare_realism(capture, MotionSet{}, {before_storing}, {"take"}, 50, 3).quantum, 0.0);
}

}  // namespace
}  // namespace mograd
