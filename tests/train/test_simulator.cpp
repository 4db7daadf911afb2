// The simulator (train/face/simulator.h): determinism, ranges, blink statistics, bilabial
// contact, the tracker model's structured error, visemes, and the presets' layout.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "train/cli/synth_command.h"
#include "train/data/dataset_io.h"
#include "train/face/simulator.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;
using synth::SequenceSpec;
using synth::SubjectStyle;

const Rig& rig() {
  static const Rig r = standard_rig();
  return r;
}

Sequence speech(std::uint64_t seed, int sentences = 3) {
  SequenceSpec spec;
  spec.id = "s";
  spec.subject = "x";
  spec.split = "train";
  spec.fps = 25.0;
  spec.sentences = sentences;
  Generator g(seed);
  return synth::simulate_sequence(rig(), synth::sample_subject_style(g), spec, seed);
}

Sequence performance(std::uint64_t seed, double fps, double seconds, const SubjectStyle* style = nullptr) {
  SequenceSpec spec;
  spec.id = "p";
  spec.subject = "x";
  spec.split = "train";
  spec.group = "performance";
  spec.fps = fps;
  spec.sentences = 0;
  spec.frames = static_cast<std::int64_t>(fps * seconds);
  spec.store_visemes = false;
  Generator g(seed);
  const SubjectStyle s = style ? *style : synth::sample_subject_style(g);
  return synth::simulate_sequence(rig(), s, spec, seed);
}

bool same(const Tensor& a, const Tensor& b) {
  return a.shape() == b.shape() && std::memcmp(a.data<float>(), b.data<float>(), a.nbytes()) == 0;
}

std::vector<double> column(const Tensor& w, const char* name) {
  const std::int64_t T = w.size(0), C = w.size(1), k = rig().channel_index(name);
  std::vector<double> v(T);
  for (std::int64_t i = 0; i < T; ++i) v[i] = w.data<float>()[i * C + k];
  return v;
}

// Frames where a blink peaks in the clean track (local max above 0.95 after a rise from < 0.5).
std::vector<std::int64_t> blink_peaks(const std::vector<double>& b) {
  std::vector<std::int64_t> peaks;
  bool armed = true;
  std::int64_t best = -1;
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(b.size()); ++i) {
    if (armed && b[i] > 0.5) armed = false, best = i;
    if (!armed) {
      if (b[i] > b[best]) best = i;
      if (b[i] < 0.3) {
        if (b[best] > 0.95) peaks.push_back(best);
        armed = true;
      }
    }
  }
  return peaks;
}

double mse(const std::vector<double>& a, const Tensor& b) {
  double s = 0.0;
  const float* y = b.data<float>();
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - y[i]) * (a[i] - y[i]);
  return s / static_cast<double>(a.size());
}

// Causal exponential smoothing, y[n] = keep·y[n−1] + (1 − keep)·x[n], per channel.
std::vector<double> exp_smooth(const Tensor& x, double keep) {
  const std::int64_t T = x.size(0), C = x.size(1);
  std::vector<double> y(T * C);
  const float* p = x.data<float>();
  for (std::int64_t i = 0; i < T; ++i)
    for (std::int64_t k = 0; k < C; ++k)
      y[i * C + k] = i == 0 ? p[k] : keep * y[(i - 1) * C + k] + (1 - keep) * p[i * C + k];
  return y;
}

// Centred Gaussian smoothing (σ in frames, truncated at 3σ, renormalised at the ends).
std::vector<double> gauss_smooth(const Tensor& x, double sigma) {
  const std::int64_t T = x.size(0), C = x.size(1), r = static_cast<std::int64_t>(std::ceil(3 * sigma));
  std::vector<double> y(T * C, 0.0), kern(2 * r + 1);
  for (std::int64_t j = -r; j <= r; ++j) kern[j + r] = std::exp(-0.5 * j * j / (sigma * sigma));
  const float* p = x.data<float>();
  for (std::int64_t i = 0; i < T; ++i) {
    double norm = 0.0;
    for (std::int64_t j = std::max(-r, -i); j <= std::min(r, T - 1 - i); ++j) {
      norm += kern[j + r];
      for (std::int64_t k = 0; k < C; ++k) y[i * C + k] += kern[j + r] * p[(i + j) * C + k];
    }
    for (std::int64_t k = 0; k < C; ++k) y[i * C + k] /= norm;
  }
  return y;
}

TEST(Simulator, DeterministicForASeed) {
  const Sequence a = speech(7), b = speech(7), c = speech(8);
  EXPECT_TRUE(same(a.clean, b.clean));
  EXPECT_TRUE(same(a.noisy, b.noisy));
  EXPECT_EQ(a.visemes, b.visemes);
  EXPECT_FALSE(a.clean.shape() == c.clean.shape() && same(a.clean, c.clean));
  const Dataset d1 = synth::synthesize_preset("demo", 3), d2 = synth::synthesize_preset("demo", 3);
  ASSERT_EQ(d1.sequences.size(), d2.sequences.size());
  for (std::size_t i = 0; i < d1.sequences.size(); ++i) {
    EXPECT_TRUE(same(d1.sequences[i].clean, d2.sequences[i].clean)) << i;
    EXPECT_TRUE(same(d1.sequences[i].noisy, d2.sequences[i].noisy)) << i;
  }
}

TEST(Simulator, WeightsInUnitRange) {
  for (const Sequence& s : {speech(1), performance(2, 60.0, 30.0)}) {
    for (const Tensor* t : {&s.clean, &s.noisy}) {
      const float* p = t->data<float>();
      for (std::int64_t i = 0; i < t->numel(); ++i) ASSERT_TRUE(p[i] >= 0.0f && p[i] <= 1.0f) << i << " " << p[i];
    }
    // time stamps follow the frame rate
    EXPECT_DOUBLE_EQ(s.time.data<double>()[s.frames() - 1], (s.frames() - 1) / s.fps);
  }
}

// Continuous time: at 120 fps the mouth moves smoothly (no jumps from windowing or segments),
// and the same time line sampled at 30 fps agrees with every 4th frame at 120 fps.
TEST(Simulator, ContinuousTimeSampling) {
  const Sequence fast = performance(51, 120.0, 40.0), slow = performance(51, 30.0, 40.0);
  const std::int64_t C = rig().num_channels();
  double step = 0.0;
  for (std::int64_t k : rig().channels_in(FaceGroup::lower_face))
    for (std::int64_t i = 1; i < fast.frames(); ++i)
      step = std::max(step, std::abs(double(fast.clean.data<float>()[i * C + k]) - fast.clean.data<float>()[(i - 1) * C + k]));
  EXPECT_LT(step, 0.2);
  double diff = 0.0;
  for (std::int64_t i = 0; i < slow.frames(); ++i)
    for (std::int64_t k = 0; k < C; ++k)
      diff = std::max(diff, std::abs(double(slow.clean.data<float>()[i * C + k]) - fast.clean.data<float>()[4 * i * C + k]));
  EXPECT_LT(diff, 1e-6);
}

TEST(Simulator, BlinkRateWithinRange) {
  for (double rate : {10.0, 18.0, 25.0}) {
    SubjectStyle style;
    style.blink_rate = rate;
    int blinks = 0;
    double minutes = 0.0;
    for (std::uint64_t seed : {11, 12}) {
      const Sequence s = performance(seed, 30.0, 120.0, &style);
      const auto l = column(s.clean, "eyeBlinkLeft"), r = column(s.clean, "eyeBlinkRight");
      std::vector<double> m(l.size());
      for (std::size_t i = 0; i < l.size(); ++i) m[i] = std::max(l[i], r[i]);
      for (std::size_t i = 1; i < m.size(); ++i) blinks += m[i - 1] < 0.3 && m[i] >= 0.3;
      minutes += 2.0;
    }
    const double measured = blinks / minutes;
    EXPECT_GT(measured, 0.6 * rate) << rate;
    EXPECT_LT(measured, 1.4 * rate) << rate;
    EXPECT_GE(measured, 6.0);
    EXPECT_LE(measured, 30.0);
  }
}

TEST(Simulator, CleanBilabialsCloseTheLips) {
  const std::int64_t mid = rig().distance_index("lip_gap_mid"), left = rig().distance_index("lip_gap_left"),
                     right = rig().distance_index("lip_gap_right"), D = rig().num_distances();
  const double neutral = rig().distance_map().at_neutral().data<float>()[mid];
  int bilabial = 0, labiodental = 0;
  double open_gap = 0.0, roll = 0.0;
  int open_frames = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    const Sequence s = speech(seed, 4);
    const Tensor d = rig().distances(s.clean);
    const float* p = d.data<float>();
    const auto rl = column(s.clean, "mouthRollLower");
    for (std::int64_t i = 0; i < s.frames(); ++i) {
      if (s.visemes[i] == synth::kVisemeMBP) {
        ++bilabial;
        // ARKit semantics: mouthClose does not exceed jawOpen by much
        EXPECT_LT(s.clean.data<float>()[i * rig().num_channels() + rig().channel_index("mouthClose")],
                  s.clean.data<float>()[i * rig().num_channels() + rig().channel_index("jawOpen")] + 0.1) << "frame " << i;
        EXPECT_NEAR(p[i * D + mid], 0.0, 0.01) << "frame " << i;
        EXPECT_NEAR(p[i * D + left], 0.0, 0.05) << "frame " << i;
        EXPECT_NEAR(p[i * D + right], 0.0, 0.05) << "frame " << i;
      } else if (s.visemes[i] == synth::kVisemeFV) {
        ++labiodental;
        roll += rl[i];
      } else if (s.visemes[i] == 2) {  // AA: open
        ++open_frames;
        open_gap += p[i * D + mid];
      }
    }
  }
  EXPECT_GT(bilabial, 10);
  ASSERT_GT(labiodental, 3);
  EXPECT_GT(roll / labiodental, 0.2);  // F/V raise (roll) the lower lip
  ASSERT_GT(open_frames, 10);
  EXPECT_GT(open_gap / open_frames, neutral + 0.3);  // vowels open the mouth
}

TEST(Simulator, NoisyBlinksAreShallower) {
  double clean_sum = 0.0, noisy_sum = 0.0;
  int n = 0;
  for (std::uint64_t seed : {21, 22, 23}) {
    const Sequence s = performance(seed, 60.0, 60.0);
    for (const char* ch : {"eyeBlinkLeft", "eyeBlinkRight"}) {
      const auto c = column(s.clean, ch), y = column(s.noisy, ch);
      for (std::int64_t p : blink_peaks(c)) {
        double m = 0.0;
        for (std::int64_t j = p; j < std::min<std::int64_t>(p + 8, static_cast<std::int64_t>(y.size())); ++j) m = std::max(m, y[j]);
        clean_sum += c[p], noisy_sum += m, ++n;
      }
    }
  }
  ASSERT_GT(n, 20);
  EXPECT_GT(clean_sum / n, 0.95);
  EXPECT_LT(noisy_sum / n, 0.8);  // compressed: ~0.5–0.7 at a full closure
}

// The same clean takes through each tracker model: ARKit keeps the blinks (they cross 0.5
// with the wrong depth), the thesis's video tracker flattens them and errs far more.
TEST(Simulator, TrackerModelsDifferWhereTheirTrackersDo) {
  std::map<std::string, double> crossed, error;
  int blinks = 0;
  for (std::uint64_t seed : {41, 42, 43}) {
    const Sequence s = performance(seed, 60.0, 60.0);
    for (synth::TrackerModel model : {synth::TrackerModel::thesis, synth::TrackerModel::arkit}) {
      Generator g(seed + 100);
      const Tensor noisy = synth::apply_tracker(rig(), s.clean, 60.0, synth::sample_tracker_params(g, model), g);
      const std::string name = synth::tracker_model_name(model);
      std::vector<double> clean(s.clean.data<float>(), s.clean.data<float>() + s.clean.numel());
      error[name] += mse(clean, noisy) / 3;
      for (const char* ch : {"eyeBlinkLeft", "eyeBlinkRight"}) {
        const auto c = column(s.clean, ch), y = column(noisy, ch);
        for (std::int64_t p : blink_peaks(c)) {
          if (c[p] < 0.9) continue;  // full blinks only
          double m = 0.0;
          for (std::int64_t j = p; j < std::min<std::int64_t>(p + 8, static_cast<std::int64_t>(y.size())); ++j) m = std::max(m, y[j]);
          crossed[name] += m > 0.5;
          blinks += model == synth::TrackerModel::thesis;
        }
      }
    }
  }
  ASSERT_GT(blinks, 20);
  EXPECT_GT(crossed["arkit"] / blinks, 0.8);
  EXPECT_LT(crossed["thesis"] / blinks, 0.3);
  EXPECT_GT(error["thesis"], 3 * error["arkit"]) << error["thesis"] << " vs " << error["arkit"];
  EXPECT_EQ(synth::parse_tracker_model("arkit"), synth::TrackerModel::arkit);
  EXPECT_THROW(synth::parse_tracker_model("kinect"), Error);
}

// A dropped camera frame: the tracker repeats its last output, every channel exactly.
TEST(Simulator, HeldFramesRepeatTheFrameBefore) {
  const Sequence s = performance(44, 60.0, 30.0);
  synth::TrackerParams p;
  p.hold_rate = 120.0;
  p.spike_rate = p.occlusion_rate = 0.0;
  Generator g(5);
  const Tensor noisy = synth::apply_tracker(rig(), s.clean, 60.0, p, g);
  const std::int64_t T = noisy.size(0), C = noisy.size(1);
  const float* y = noisy.data<float>();
  int repeats = 0;
  for (std::int64_t i = 1; i < T; ++i) repeats += std::memcmp(y + i * C, y + (i - 1) * C, C * sizeof(float)) == 0;
  EXPECT_GE(repeats, 40);   // ~60 holds of 1-2 frames in 30 s
  EXPECT_LE(repeats, 120);  // and the rest of the take moves
}

TEST(Simulator, SmoothingRemovesLessThanAQuarterOfTheError) {
  for (std::uint64_t seed : {31, 32, 33}) {
    for (const Sequence& s : {performance(seed, 30.0, 60.0), speech(seed, 4)}) {
      std::vector<double> clean(s.clean.data<float>(), s.clean.data<float>() + s.clean.numel());
      const double raw = mse(clean, s.noisy);
      double best = raw;
      auto score = [&](const std::vector<double>& y) {
        double e = 0.0;
        for (std::size_t i = 0; i < y.size(); ++i) e += (y[i] - clean[i]) * (y[i] - clean[i]);
        best = std::min(best, e / static_cast<double>(y.size()));
      };
      for (double g : {0.3, 0.5, 0.8}) score(exp_smooth(s.noisy, g)), score(exp_smooth(s.noisy, 1 - g));
      for (double sigma : {1.0, 2.0, 5.0}) score(gauss_smooth(s.noisy, sigma));
      EXPECT_GT(raw, 1e-4) << seed;
      EXPECT_LT((raw - best) / raw, 0.25) << "seed " << seed << " " << s.group << ": raw " << raw << ", best " << best;
    }
  }
}

// The same over the whole demo preset, pooled (each smoother applied to every sequence).
TEST(Simulator, SmoothingOverTheDemoPreset) {
  const Dataset d = synth::synthesize_preset("demo", 2);
  std::vector<double> err(7, 0.0);  // raw, 3 exponential, 3 Gaussian
  double n = 0.0;
  for (const Sequence& s : d.sequences) {
    const float* c = s.clean.data<float>();
    auto sq = [&](const std::vector<double>& y) {
      double e = 0.0;
      for (std::size_t i = 0; i < y.size(); ++i) e += (y[i] - c[i]) * (y[i] - c[i]);
      return e;
    };
    err[0] += sq(std::vector<double>(s.noisy.data<float>(), s.noisy.data<float>() + s.noisy.numel()));
    for (int j = 0; j < 3; ++j) err[1 + j] += sq(exp_smooth(s.noisy, std::array<double, 3>{0.3, 0.5, 0.8}[j]));
    for (int j = 0; j < 3; ++j) err[4 + j] += sq(gauss_smooth(s.noisy, std::array<double, 3>{1.0, 2.0, 5.0}[j]));
    n += static_cast<double>(s.clean.numel());
  }
  const double best = *std::min_element(err.begin() + 1, err.end());
  EXPECT_LT((err[0] - best) / err[0], 0.25);
}

TEST(Simulator, VisemesPerFrameIn18Classes) {
  std::set<int> seen;
  for (std::uint64_t seed : {41, 42}) {
    const Sequence s = speech(seed, 4);
    ASSERT_EQ(static_cast<std::int64_t>(s.visemes.size()), s.frames());
    EXPECT_EQ(s.visemes.front(), synth::kVisemeSil);  // leading silence
    EXPECT_EQ(s.visemes.back(), synth::kVisemeSil);
    for (std::int8_t v : s.visemes) {
      ASSERT_GE(v, 0);
      ASSERT_LT(v, synth::kNumVisemes);
      seen.insert(v);
    }
  }
  EXPECT_GE(seen.size(), 15u);
  EXPECT_STREQ(synth::viseme_name(synth::kVisemeMBP), "M+B+P");
  EXPECT_STREQ(synth::viseme_name(synth::kVisemeFV), "F+V");
}

TEST(Simulator, DemoPresetIsAValidDatasetSplitBySubject) {
  const Dataset d = synth::synthesize_preset("demo", 1);
  validate_dataset(d, "demo");
  EXPECT_EQ(d.channels, rig().channel_names());
  ASSERT_TRUE(d.rig.has_value());
  std::map<std::string, std::set<std::string>> split_of_subject;
  std::set<std::string> splits, groups;
  std::int64_t frames = 0;
  double seconds = 0.0;
  for (const Sequence& s : d.sequences) {
    split_of_subject[s.subject].insert(s.split);
    splits.insert(s.split);
    groups.insert(s.group);
    frames += s.frames();
    seconds += s.frames() / s.fps;
    EXPECT_TRUE(s.noisy.defined());
    EXPECT_EQ(!s.visemes.empty(), s.group == "speech") << s.id;
  }
  for (const auto& [subject, sp] : split_of_subject) EXPECT_EQ(sp.size(), 1u) << subject;
  EXPECT_EQ(splits, (std::set<std::string>{"train", "val", "test"}));
  EXPECT_EQ(groups, (std::set<std::string>{"speech", "performance"}));
  EXPECT_GT(seconds, 120.0);  // a few minutes of animation
  EXPECT_THROW(synth::synthesize_preset("nope", 1), Error);
}

TEST(Simulator, SynthCommandWritesTheDemo) {
  const fs::path out = fs::temp_directory_path() / ("mograd_synth_" + std::to_string(::getpid()) + ".h5");
  SynthArgs args;
  args.out = out.string();
  args.seed = 5;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run_synth(args), 0);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Dataset d = read_dataset(out.string());
  EXPECT_EQ(d.sequences.size(), synth::synthesize_preset("demo", 5).sequences.size());
  EXPECT_LT(secs, 10.0);
  fs::remove(out);
}

// The full thesis preset: its sizes, and the time limit (it takes ~1.5 s here).
TEST(Simulator, ThesisPreset) {
  const fs::path out = fs::temp_directory_path() / ("mograd_synth_thesis_" + std::to_string(::getpid()) + ".h5");
  SynthArgs args;
  args.out = out.string();
  args.preset = "thesis";
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(run_synth(args), 0);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(secs, 120.0);
  const Dataset d = read_dataset(out.string());
  std::int64_t perf = 0, speech_seqs = 0;
  for (const Sequence& s : d.sequences) {
    if (s.group == "performance") perf += s.frames();
    if (s.group == "speech") {
      ++speech_seqs;
      EXPECT_EQ(s.fps, 25.0);
    }
  }
  EXPECT_EQ(perf, 286000);
  EXPECT_EQ(speech_seqs, 14 * 40);
  fs::remove(out);
}

}  // namespace
}  // namespace mograd
