#include "train/face/simulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <map>

#include "tensor/error.h"

namespace mograd::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// Channel indices of the standard names (-1 when the rig lacks one).
struct Ch {
  std::int64_t jaw, close, funnel, pucker, left, right, smileL, smileR, frownL, frownR, stretchL, stretchR, rollLower,
      rollUpper, shrugLower, shrugUpper, pressL, pressR, lowerDownL, lowerDownR, upperUpL, upperUpR, puff, blinkL,
      blinkR, wideL, wideR, squintL, squintR, browDownL, browDownR, browInnerUp, browOuterL, browOuterR;
  explicit Ch(const Rig& r) {
    auto f = [&](const char* n) { return r.has_channel(n) ? r.channel_index(n) : -1; };
    jaw = f("jawOpen"), close = f("mouthClose"), funnel = f("mouthFunnel"), pucker = f("mouthPucker");
    left = f("mouthLeft"), right = f("mouthRight"), smileL = f("mouthSmileLeft"), smileR = f("mouthSmileRight");
    frownL = f("mouthFrownLeft"), frownR = f("mouthFrownRight"), stretchL = f("mouthStretchLeft");
    stretchR = f("mouthStretchRight"), rollLower = f("mouthRollLower"), rollUpper = f("mouthRollUpper");
    shrugLower = f("mouthShrugLower"), shrugUpper = f("mouthShrugUpper"), pressL = f("mouthPressLeft");
    pressR = f("mouthPressRight"), lowerDownL = f("mouthLowerDownLeft"), lowerDownR = f("mouthLowerDownRight");
    upperUpL = f("mouthUpperUpLeft"), upperUpR = f("mouthUpperUpRight"), puff = f("cheekPuff");
    blinkL = f("eyeBlinkLeft"), blinkR = f("eyeBlinkRight"), wideL = f("eyeWideLeft"), wideR = f("eyeWideRight");
    squintL = f("eyeSquintLeft"), squintR = f("eyeSquintRight"), browDownL = f("browDownLeft");
    browDownR = f("browDownRight"), browInnerUp = f("browInnerUp"), browOuterL = f("browOuterUpLeft");
    browOuterR = f("browOuterUpRight");
  }
};

// A sparse pose: (channel, weight) pairs, symmetric pairs written out.
using Pose = std::vector<std::pair<std::int64_t, double>>;

struct VisemeInfo {
  const char* name;
  double dominance;  // strength of the dominance function
  bool vowel;
};
constexpr std::array<VisemeInfo, kNumVisemes> kVisemes = {{
    {"sil", 0.8, false},     {"AO+OY", 1.0, true},  {"AA+AE+AY", 1.0, true}, {"EH+EY", 1.0, true},
    {"IH+IY+EE+IX", 1.0, true}, {"OH+OW", 1.0, true}, {"AH+ER", 1.0, true}, {"UW+AW+UH", 1.1, true},
    {"JH", 0.9, false},      {"G+K+H", 0.35, false}, {"L+N+T+D", 0.4, false}, {"S+Z", 0.7, false},
    {"Sh+Ch+Zh", 0.9, false}, {"TH+DH", 0.6, false}, {"F+V", 2.0, false},   {"M+B+P", 3.0, false},
    {"W", 1.3, false},       {"R", 0.8, false},
}};

Pose viseme_pose(const Ch& c, int v) {
  auto both = [](std::int64_t l, std::int64_t r, double w) { return Pose{{l, w}, {r, w}}; };
  Pose p;
  auto add = [&](Pose q) { p.insert(p.end(), q.begin(), q.end()); };
  switch (v) {
    case 0: add({{c.jaw, 0.02}}); break;
    case 1: add({{c.jaw, 0.45}, {c.funnel, 0.35}, {c.pucker, 0.1}}); break;
    case 2: add({{c.jaw, 0.6}}); add(both(c.stretchL, c.stretchR, 0.1)); add(both(c.lowerDownL, c.lowerDownR, 0.2)); break;
    case 3: add({{c.jaw, 0.35}}); add(both(c.stretchL, c.stretchR, 0.25)); add(both(c.smileL, c.smileR, 0.1));
            add(both(c.lowerDownL, c.lowerDownR, 0.15)); break;
    case 4: add({{c.jaw, 0.18}}); add(both(c.stretchL, c.stretchR, 0.35)); add(both(c.smileL, c.smileR, 0.2));
            add(both(c.upperUpL, c.upperUpR, 0.1)); break;
    case 5: add({{c.jaw, 0.35}, {c.funnel, 0.5}, {c.pucker, 0.25}}); break;
    case 6: add({{c.jaw, 0.4}, {c.funnel, 0.1}}); add(both(c.lowerDownL, c.lowerDownR, 0.15)); break;
    case 7: add({{c.jaw, 0.15}, {c.pucker, 0.7}, {c.funnel, 0.3}}); break;
    case 8: add({{c.jaw, 0.15}, {c.funnel, 0.45}, {c.pucker, 0.2}}); add(both(c.upperUpL, c.upperUpR, 0.2)); break;
    case 9: add({{c.jaw, 0.3}}); add(both(c.stretchL, c.stretchR, 0.1)); break;
    case 10: add({{c.jaw, 0.22}}); add(both(c.stretchL, c.stretchR, 0.1)); add(both(c.upperUpL, c.upperUpR, 0.1)); break;
    case 11: add({{c.jaw, 0.08}}); add(both(c.stretchL, c.stretchR, 0.3)); add(both(c.smileL, c.smileR, 0.1));
             add(both(c.upperUpL, c.upperUpR, 0.15)); add(both(c.lowerDownL, c.lowerDownR, 0.1)); break;
    case 12: add({{c.jaw, 0.12}, {c.funnel, 0.5}, {c.pucker, 0.3}}); add(both(c.upperUpL, c.upperUpR, 0.2)); break;
    case 13: add({{c.jaw, 0.15}}); add(both(c.lowerDownL, c.lowerDownR, 0.1)); break;
    // F/V: lower lip raised and rolled in under the upper teeth.
    case 14: add({{c.jaw, 0.1}, {c.rollLower, 0.6}, {c.shrugLower, 0.3}}); add(both(c.upperUpL, c.upperUpR, 0.2)); break;
    // M/B/P: lips pressed; contact itself is enforced after blending.
    case 15: add({{c.jaw, 0.05}}); add(both(c.pressL, c.pressR, 0.5)); break;
    case 16: add({{c.jaw, 0.1}, {c.pucker, 0.8}, {c.funnel, 0.2}}); break;
    case 17: add({{c.jaw, 0.15}, {c.pucker, 0.4}, {c.funnel, 0.3}}); break;
    default: break;
  }
  p.erase(std::remove_if(p.begin(), p.end(), [](const auto& e) { return e.first < 0; }), p.end());
  return p;
}

struct Phone {
  double start, end;
  int viseme;
  bool stressed;
};

// Vowel and consonant viseme draws (rough English frequencies).
int draw_vowel(Generator& g) {
  static const std::array<std::pair<int, double>, 7> v = {{{1, 0.1}, {2, 0.22}, {3, 0.15}, {4, 0.22}, {5, 0.09}, {6, 0.14}, {7, 0.08}}};
  double u = g.uniform();
  for (auto [k, p] : v) {
    if (u < p) return k;
    u -= p;
  }
  return 2;
}
int draw_consonant(Generator& g) {
  static const std::array<std::pair<int, double>, 10> v = {
      {{8, 0.03}, {9, 0.12}, {10, 0.3}, {11, 0.12}, {12, 0.04}, {13, 0.06}, {14, 0.07}, {15, 0.12}, {16, 0.06}, {17, 0.08}}};
  double u = g.uniform();
  for (auto [k, p] : v) {
    if (u < p) return k;
    u -= p;
  }
  return 10;
}

// One sentence from time t; returns the end time (after the trailing sentence pause is not added).
double add_sentence(std::vector<Phone>& phones, double t, double rate, Generator& g) {
  // 8–22 words: sentences of ~9 s on average, as the B3D(AC)² corpus (560 sentences, ~85 min)
  const int words = 8 + static_cast<int>(g.below(15));
  for (int w = 0; w < words; ++w) {
    const int syllables = 1 + static_cast<int>(g.below(3));
    const int stressed = static_cast<int>(g.below(syllables));
    for (int s = 0; s < syllables; ++s) {
      if (g.bernoulli(0.8)) {  // onset
        const double d = g.uniform(0.045, 0.12) / rate;
        phones.push_back({t, t + d, draw_consonant(g), false});
        t += d;
      }
      const double d = g.uniform(0.07, 0.2) / rate * (s == stressed ? 1.25 : 1.0);
      phones.push_back({t, t + d, draw_vowel(g), s == stressed});
      t += d;
      if (g.bernoulli(0.35)) {  // coda
        const double dc = g.uniform(0.045, 0.12) / rate;
        phones.push_back({t, t + dc, draw_consonant(g), false});
        t += dc;
      }
    }
    if (w + 1 < words && g.bernoulli(0.15)) {
      const double d = g.uniform(0.12, 0.35);
      phones.push_back({t, t + d, kVisemeSil, false});
      t += d;
    }
  }
  return t;
}

struct Blink {
  double start, close, hold, open, depthL, depthR, offsetR;
};

double blink_profile(const Blink& b, double t) {
  double u = t - b.start;
  if (u <= 0) return 0.0;
  if (u < b.close) return smoothstep(u / b.close);
  u -= b.close;
  if (u < b.hold) return 1.0;
  u -= b.hold;
  if (u < b.open) return 1.0 - smoothstep(u / b.open);
  return 0.0;
}

struct ExprSegment {
  double start, end;
  int emotion;
  double intensity;
  double trans;  // transition duration into the next segment
};

Pose emotion_pose(const Ch& c, int e) {
  Pose p;
  switch (e) {
    case 1: p = {{c.smileL, 0.7}, {c.smileR, 0.7}, {c.squintL, 0.3}, {c.squintR, 0.3}, {c.puff, 0.05}}; break;
    case 2: p = {{c.frownL, 0.5}, {c.frownR, 0.5}, {c.browInnerUp, 0.6}, {c.shrugLower, 0.2}}; break;
    case 3: p = {{c.browInnerUp, 0.6}, {c.browOuterL, 0.7}, {c.browOuterR, 0.7}, {c.wideL, 0.5}, {c.wideR, 0.5}, {c.jaw, 0.12}}; break;
    case 4: p = {{c.browDownL, 0.7}, {c.browDownR, 0.7}, {c.squintL, 0.3}, {c.squintR, 0.3}, {c.pressL, 0.3}, {c.pressR, 0.3},
                 {c.frownL, 0.2}, {c.frownR, 0.2}}; break;
    case 5: p = {{c.upperUpL, 0.4}, {c.upperUpR, 0.4}, {c.browDownL, 0.4}, {c.browDownR, 0.4}, {c.squintL, 0.3},
                 {c.squintR, 0.3}, {c.shrugUpper, 0.3}}; break;
    case 6: p = {{c.browInnerUp, 0.6}, {c.wideL, 0.5}, {c.wideR, 0.5}, {c.stretchL, 0.4}, {c.stretchR, 0.4}}; break;
    default: break;
  }
  p.erase(std::remove_if(p.begin(), p.end(), [](const auto& x) { return x.first < 0; }), p.end());
  return p;
}

bool is_left(const std::string& n) { return n.ends_with("Left"); }
bool is_right(const std::string& n) { return n.ends_with("Right"); }

Tensor to_tensor(const std::vector<float>& w, std::int64_t T, std::int64_t C) {
  Tensor t = Tensor::empty({T, C});
  if (T * C > 0) std::memcpy(t.data<float>(), w.data(), w.size() * sizeof(float));
  return t;
}

}  // namespace

const char* viseme_name(int viseme) {
  if (viseme < 0 || viseme >= kNumVisemes) fail("[synth] viseme {} out of range [0, {})", viseme, kNumVisemes);
  return kVisemes[viseme].name;
}

SubjectStyle sample_subject_style(Generator& g) {
  SubjectStyle s;
  s.amplitude = g.uniform(0.75, 1.25);
  s.speech_rate = g.uniform(0.8, 1.25);
  s.blink_rate = g.uniform(10.0, 25.0);
  s.asymmetry = g.uniform(-0.15, 0.15);
  s.expressiveness = g.uniform(0.3, 1.0);
  return s;
}

const char* tracker_model_name(TrackerModel model) { return model == TrackerModel::arkit ? "arkit" : "thesis"; }

TrackerModel parse_tracker_model(std::string_view name) {
  if (name == "thesis") return TrackerModel::thesis;
  if (name == "arkit") return TrackerModel::arkit;
  fail("[synth] unknown tracker '{}' (expected thesis or arkit)", name);
}

// The ranges of each model; docs/tracker-models.md says how they were calibrated.
TrackerParams sample_tracker_params(Generator& g, TrackerModel model) {
  TrackerParams p;
  if (model == TrackerModel::thesis) {
    p.response_spread = 0.6;
    p.crosstalk = g.uniform(0.6, 1.4);
    p.gain_loss = g.uniform(0.4, 0.8);
    p.eye_cap = g.uniform(0.5, 0.75);
    p.face_cap = g.uniform(0.6, 0.95);
    p.lag_s = g.uniform(0.0, 0.03);
    p.tau_s = g.uniform(0.01, 0.04);
    p.offset = g.uniform(0.06, 0.13);
    p.drift_amp = g.uniform(0.015, 0.06);
    p.spurious_rate = g.uniform(20.0, 60.0);
    p.occlusion_rate = g.uniform(0.5, 3.0);
    p.hold_rate = g.uniform(0.0, 6.0);
    p.spike_rate = g.uniform(2.0, 10.0);
    p.jitter = g.uniform(0.03, 0.05);
    p.jitter_tau_s = g.uniform(0.02, 0.05);
  } else {
    p.response_spread = 0.2;
    p.crosstalk = g.uniform(0.4, 1.0);
    p.gain_loss = g.uniform(0.05, 0.3);
    p.eye_cap = g.uniform(0.8, 1.5);
    p.face_cap = g.uniform(0.9, 1.5);
    p.lag_s = g.uniform(0.0, 0.02);
    p.tau_s = g.uniform(0.02, 0.05);
    p.offset = g.uniform(0.01, 0.04);
    p.drift_amp = g.uniform(0.005, 0.02);
    p.spurious_rate = g.uniform(2.0, 8.0);
    p.occlusion_rate = g.uniform(0.2, 1.0);
    p.hold_rate = g.uniform(1.0, 5.0);
    p.spike_rate = g.uniform(0.0, 1.0);
    p.jitter = g.uniform(0.001, 0.003);
    p.jitter_tau_s = g.uniform(0.03, 0.08);
  }
  return p;
}

namespace {

// --- the sources of a take's motion, drawn in this order from its generator -----------------

// The phones of a take and its length: sentences with pauses (speech), or talk bursts
// between silences over exactly spec.frames (performance).
struct Timeline {
  std::vector<Phone> phones;
  double duration = 0.0;
  std::int64_t frames = 0;
};

Timeline phone_timeline(const SequenceSpec& spec, double rate, Generator& g) {
  Timeline tl;
  std::vector<Phone>& phones = tl.phones;
  if (spec.sentences > 0) {
    double t = g.uniform(0.3, 0.8);
    phones.push_back({0.0, t, kVisemeSil, false});
    for (int s = 0; s < spec.sentences; ++s) {
      t = add_sentence(phones, t, rate, g);
      const double pause = s + 1 < spec.sentences ? g.uniform(0.35, 1.0) : g.uniform(0.3, 0.8);
      phones.push_back({t, t + pause, kVisemeSil, false});
      t += pause;
    }
    tl.duration = t;
  } else {
    if (spec.frames < 1) fail("[synth] sequence '{}': a performance needs frames ≥ 1", spec.id);
    tl.duration = static_cast<double>(spec.frames) / spec.fps;
    double t = 0.0;
    while (t < tl.duration) {
      const double silence = g.uniform(0.8, 5.0);
      phones.push_back({t, t + silence, kVisemeSil, false});
      t += silence;
      const int burst = 1 + static_cast<int>(g.below(4));
      for (int s = 0; s < burst && t < tl.duration; ++s) {
        t = add_sentence(phones, t, rate, g);
        const double pause = g.uniform(0.35, 1.0);
        phones.push_back({t, t + pause, kVisemeSil, false});
        t += pause;
      }
    }
  }
  tl.frames = spec.sentences > 0 ? std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(tl.duration * spec.fps)))
                                 : spec.frames;
  return tl;
}

std::vector<Blink> sample_blinks(const SubjectStyle& style, double duration, Generator& g) {
  std::vector<Blink> blinks;
  const double mean = 60.0 / style.blink_rate;
  double t = g.uniform(0.0, mean);
  while (t < duration) {
    Blink b;
    b.start = t;
    const double d = g.uniform(0.1, 0.4);
    b.hold = g.uniform(0.0, 0.03);
    b.close = 0.3 * (d - b.hold);
    b.open = d - b.hold - b.close;
    b.offsetR = g.uniform(-0.008, 0.008);
    const double kind = g.uniform();
    if (kind < 0.83) {
      b.depthL = b.depthR = 1.0;
    } else if (kind < 0.96) {
      b.depthL = g.uniform(0.35, 0.7);
      b.depthR = std::clamp(b.depthL + g.uniform(-0.05, 0.05), 0.0, 1.0);
    } else if (g.bernoulli(0.5)) {
      b.depthL = 1.0, b.depthR = 0.0;
    } else {
      b.depthL = 0.0, b.depthR = 1.0;
    }
    blinks.push_back(b);
    // renewal: 30 % of the mean fixed, the rest exponential (min gap 0.3 s)
    t += std::max(0.3, 0.3 * mean + 0.7 * mean * -std::log(1.0 - g.uniform()));
  }
  return blinks;
}

std::vector<ExprSegment> sample_expressions(const SubjectStyle& style, double duration, Generator& g) {
  std::vector<ExprSegment> segs;
  double t = 0.0;
  while (t < duration + 1.0) {
    ExprSegment s;
    s.start = t;
    s.end = t + g.uniform(2.0, 8.0);
    s.emotion = g.bernoulli(0.3) ? 0 : 1 + static_cast<int>(g.below(6));
    s.intensity = g.uniform(0.3, 1.0) * style.expressiveness;
    s.trans = g.uniform(0.4, 1.5);
    segs.push_back(s);
    t = s.end;
  }
  return segs;
}

// Brow emphasis pulses on stressed syllables.
struct Pulse {
  double centre, width, inner, outer;
};

std::vector<Pulse> sample_brow_pulses(const std::vector<Phone>& phones, const SubjectStyle& style, Generator& g) {
  std::vector<Pulse> pulses;
  for (const Phone& p : phones)
    if (p.stressed && g.bernoulli(0.5)) {
      const double a = g.uniform(0.15, 0.4) * style.expressiveness;
      pulses.push_back({0.5 * (p.start + p.end), g.uniform(0.08, 0.16), a, a * g.uniform(0.3, 1.0)});
    }
  return pulses;
}

// Micro-motion: 3 sinusoids per channel.
struct Sine {
  double amp, freq, phase;
};
using MicroMotion = std::vector<std::array<Sine, 3>>;

MicroMotion sample_micro_motion(std::int64_t channels, Generator& g) {
  MicroMotion micro(static_cast<std::size_t>(channels));
  for (auto& m : micro)
    for (Sine& s : m) s = {g.uniform(0.002, 0.01) / 3.0, g.uniform(0.1, 1.5), g.uniform(0.0, 2 * kPi)};
  return micro;
}

// lip_gap_mid as a function of the weights, from the rig's distance map of that one axis
// distance: gap(w) = o + Σ_c w_c b_c + Σ_k w_{a_k} w_{b_k} q_k. A corrective multiplies two
// different channels, so the gap is affine in mouthClose with the others held: the weight
// that closes it is one division, exact (no Newton steps needed), the slope including the
// correctives mouthClose takes part in (jawOpen × mouthClose).
struct LipContact {
  bool possible = false;
  double offset = 0.0;
  std::vector<double> basis, corrective;
  std::vector<RigCorrective> pairs;

  // {the gap with mouthClose at 0, d(gap)/d(mouthClose)} at weights w.
  std::pair<double, double> gap_and_slope(const std::vector<double>& w, std::int64_t close) const {
    double rest = offset, slope = basis[close];
    for (std::size_t c = 0; c < basis.size(); ++c)
      if (static_cast<std::int64_t>(c) != close) rest += w[c] * basis[c];
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto [a, b] = pairs[k];
      if (a == close) slope += w[b] * corrective[k];
      else if (b == close) slope += w[a] * corrective[k];
      else rest += w[a] * w[b] * corrective[k];
    }
    return {rest, slope};
  }
};

LipContact lip_contact(const Rig& rig, const Ch& c) {
  LipContact lc;
  const auto& ds = rig.distance_definitions();
  const auto it = std::find_if(ds.begin(), ds.end(), [](const RigDistance& d) { return d.name == "lip_gap_mid"; });
  // A Euclidean gap has no sign to solve for: such a rig gets no lip contact.
  lc.possible = c.close >= 0 && it != ds.end() && it->axis != 'e';
  if (!lc.possible) return lc;
  const DistanceMap gap = rig.distance_map({it - ds.begin()});
  lc.offset = gap.offset().to_vector()[0];
  lc.basis = gap.basis().to_vector();
  lc.pairs = gap.correctives();
  if (!lc.pairs.empty()) lc.corrective = gap.corrective_basis().to_vector();
  return lc;
}

// --- one frame from the sources, walked forward in time (each source keeps a cursor) -------
class FrameComposer {
 public:
  FrameComposer(const Rig& rig, const Ch& c, const SubjectStyle& style, Timeline tl, std::vector<Blink> blinks,
                std::vector<ExprSegment> segs, std::vector<Pulse> pulses, MicroMotion micro)
      : c_(c), style_(style), phones_(std::move(tl.phones)), blinks_(std::move(blinks)), segs_(std::move(segs)),
        pulses_(std::move(pulses)), micro_(std::move(micro)), lips_(lip_contact(rig, c)),
        C_(rig.num_channels()), num_(static_cast<std::size_t>(C_)), side_(static_cast<std::size_t>(C_), 1.0) {
    for (int v = 0; v < kNumVisemes; ++v) vis_pose_.push_back(viseme_pose(c, v));
    for (int e = 0; e < 7; ++e) emo_pose_.push_back(emotion_pose(c, e));
    for (std::int64_t k = 0; k < C_; ++k) {
      const std::string& n = rig.channel_names()[k];
      if (is_left(n)) side_[k] = 1.0 + style.asymmetry;
      if (is_right(n)) side_[k] = 1.0 - style.asymmetry;
    }
  }

  // The weights w [C] at time t (frames in increasing time), and the viseme the frame shows.
  void frame(double t, std::vector<double>& w, std::int8_t& viseme) {
    std::fill(w.begin(), w.end(), 0.0);
    const double contact = speech(t, w, viseme);
    add_expressions(t, w);
    add_brow_pulses(t, w);
    add_micro_motion(t, w);
    if (contact > 0 && lips_.possible) press_lips(contact, w);
    close_lids(t, w);  // after everything else: the lid closes fully over any expression
  }

 private:
  // Speech: dominance-weighted blend of targets over nearby phones (Gaussian dominance,
  // width ≤ 0.15 s, cut at 6 widths so the window never jumps; a long pause gets two sil
  // anchors 0.1 s inside its ends, and the rest pose between them). Returns how far the lips
  // are in a bilabial's contact (0 to 1).
  double speech(double t, std::vector<double>& w, std::int8_t& viseme) {
    const std::size_t P = phones_.size();
    while (p0_ < P && phones_[p0_].end < t - 1.0) ++p0_;
    std::fill(num_.begin(), num_.end(), 0.0);
    double den = 1e-3;  // rest (neutral) dominance
    double contact = 0.0;
    for (std::size_t k = p0_; k < P && phones_[k].start < t + 1.0; ++k) {
      const Phone& ph = phones_[k];
      const double len = ph.end - ph.start;
      std::array<double, 2> centres = {0.5 * (ph.start + ph.end), 0.0};
      int anchors = 1;
      double width = std::clamp(0.4 * len, 0.035, 0.15);
      if (ph.viseme == kVisemeSil && len > 0.3) centres = {ph.start + 0.1, ph.end - 0.1}, anchors = 2, width = 0.1;
      const double amp = style_.amplitude * (ph.stressed ? 1.2 : 1.0);
      for (int a = 0; a < anchors; ++a) {
        const double z = (t - centres[a]) / width;
        if (std::abs(z) > 6.0) continue;
        const double dom = kVisemes[ph.viseme].dominance * std::exp(-0.5 * z * z);
        for (const auto& [ch, v] : vis_pose_[ph.viseme]) num_[ch] += dom * v * (ch == c_.jaw || kVisemes[ph.viseme].vowel ? amp : 1.0);
        den += dom;
      }
      if (ph.viseme == kVisemeMBP) {
        const double ramp = 0.08;  // anticipation / release
        double l = 1.0;
        if (t < ph.start) l = smoothstep(1.0 - (ph.start - t) / ramp);
        if (t > ph.end) l = smoothstep(1.0 - (t - ph.end) / ramp);
        contact = std::max(contact, l);
      }
    }
    for (std::int64_t k = 0; k < C_; ++k) w[k] = num_[k] / den;
    while (cover_ < P && phones_[cover_].end <= t) ++cover_;
    if (cover_ < P && phones_[cover_].start <= t) viseme = static_cast<std::int8_t>(phones_[cover_].viseme);
    return contact;
  }

  // Expressions, with smooth transitions at the end of each segment.
  void add_expressions(double t, std::vector<double>& w) {
    while (s0_ + 1 < segs_.size() && segs_[s0_].end <= t - segs_[s0_].trans) ++s0_;
    for (std::size_t k = s0_; k < segs_.size() && segs_[k].start <= t + 2.0; ++k) {
      const ExprSegment& s = segs_[k];
      const double prev_trans = k > 0 ? segs_[k - 1].trans : 0.0;
      const double in = k == 0 ? 1.0 : smoothstep((t - s.start + 0.5 * prev_trans) / std::max(prev_trans, 1e-6));
      const double out = 1.0 - smoothstep((t - s.end + 0.5 * s.trans) / std::max(s.trans, 1e-6));
      const double a = in * out * s.intensity;
      if (a <= 0) continue;
      for (const auto& [ch, v] : emo_pose_[s.emotion]) w[ch] += a * v;
    }
  }

  void add_brow_pulses(double t, std::vector<double>& w) {
    while (q0_ < pulses_.size() && pulses_[q0_].centre < t - 1.0) ++q0_;
    for (std::size_t k = q0_; k < pulses_.size() && pulses_[k].centre < t + 1.0; ++k) {
      const double z = (t - pulses_[k].centre) / pulses_[k].width;
      if (std::abs(z) > 6.0) continue;
      const double b = std::exp(-0.5 * z * z);
      if (c_.browInnerUp >= 0) w[c_.browInnerUp] += b * pulses_[k].inner;
      if (c_.browOuterL >= 0) w[c_.browOuterL] += b * pulses_[k].outer;
      if (c_.browOuterR >= 0) w[c_.browOuterR] += b * pulses_[k].outer;
    }
  }

  // Micro-motion and asymmetry.
  void add_micro_motion(double t, std::vector<double>& w) const {
    for (std::int64_t k = 0; k < C_; ++k) {
      double m = 0.0;
      for (const Sine& s : micro_[k]) m += s.amp * (1.0 + std::sin(2 * kPi * s.freq * t + s.phase));
      w[k] = std::clamp(w[k] * side_[k] + 0.5 * m, 0.0, 1.0);
    }
  }

  // Bilabial contact: press the lips (0.9 takes up most of the neutral 2 mm gap, so that
  // mouthClose stays ≈ ≤ jawOpen as in ARKit) and solve mouthClose so that lip_gap_mid = 0.
  void press_lips(double contact, std::vector<double>& w) const {
    for (std::int64_t ch : {c_.pressL, c_.pressR})
      if (ch >= 0) w[ch] = std::max(w[ch], 0.9 * contact);
    // shapes that part the lips give way while they are pressed together
    for (std::int64_t ch : {c_.funnel, c_.lowerDownL, c_.lowerDownR, c_.upperUpL, c_.upperUpR, c_.shrugUpper})
      if (ch >= 0) w[ch] *= 1.0 - 0.8 * contact;
    const auto [gap, slope] = lips_.gap_and_slope(w, c_.close);
    const double needed = std::clamp(gap / -slope, 0.0, 1.0);
    w[c_.close] = (1.0 - contact) * w[c_.close] + contact * needed;
  }

  void close_lids(double t, std::vector<double>& w) {
    while (b0_ < blinks_.size() && blinks_[b0_].start + 0.5 < t) ++b0_;
    double bl = 0.0, br = 0.0;
    for (std::size_t k = b0_; k < blinks_.size() && blinks_[k].start < t + 0.05; ++k) {
      bl = std::max(bl, blinks_[k].depthL * blink_profile(blinks_[k], t));
      br = std::max(br, blinks_[k].depthR * blink_profile(blinks_[k], t - blinks_[k].offsetR));
    }
    if (c_.blinkL >= 0) w[c_.blinkL] = bl + (1.0 - bl) * w[c_.blinkL];
    if (c_.blinkR >= 0) w[c_.blinkR] = br + (1.0 - br) * w[c_.blinkR];
    if (c_.wideL >= 0) w[c_.wideL] *= 1.0 - bl;
    if (c_.wideR >= 0) w[c_.wideR] *= 1.0 - br;
  }

  const Ch& c_;
  const SubjectStyle& style_;
  std::vector<Phone> phones_;
  std::vector<Blink> blinks_;
  std::vector<ExprSegment> segs_;
  std::vector<Pulse> pulses_;
  MicroMotion micro_;
  LipContact lips_;
  std::int64_t C_;
  std::vector<Pose> vis_pose_, emo_pose_;
  std::vector<double> num_, side_;
  std::size_t p0_ = 0, cover_ = 0, b0_ = 0, s0_ = 0, q0_ = 0;  // the sources' cursors
};

}  // namespace

Sequence simulate_sequence(const Rig& rig, const SubjectStyle& style, const SequenceSpec& spec, std::uint64_t seed) {
  if (!(spec.fps > 0)) fail("[synth] sequence '{}': fps must be > 0, got {}", spec.id, spec.fps);
  Generator g(seed);
  const Ch c(rig);
  const std::int64_t C = rig.num_channels();
  // The sources, drawn in this order (the order of the draws is the corpus: keep it).
  Timeline timeline = phone_timeline(spec, style.speech_rate, g);
  const std::int64_t T = timeline.frames;
  std::vector<Blink> blinks = sample_blinks(style, timeline.duration, g);
  std::vector<ExprSegment> segs = sample_expressions(style, timeline.duration, g);
  std::vector<Pulse> pulses = sample_brow_pulses(timeline.phones, style, g);
  MicroMotion micro = sample_micro_motion(C, g);
  FrameComposer composer(rig, c, style, std::move(timeline), std::move(blinks), std::move(segs), std::move(pulses),
                         std::move(micro));

  std::vector<float> W(static_cast<std::size_t>(T * C), 0.0f);
  std::vector<std::int8_t> vis(static_cast<std::size_t>(T), kVisemeSil);
  std::vector<double> w(static_cast<std::size_t>(C));
  for (std::int64_t i = 0; i < T; ++i) {
    composer.frame(static_cast<double>(i) / spec.fps, w, vis[i]);
    float* row = W.data() + i * C;
    for (std::int64_t k = 0; k < C; ++k) row[k] = static_cast<float>(std::clamp(w[k], 0.0, 1.0));
  }

  Sequence seq;
  seq.id = spec.id;
  seq.subject = spec.subject;
  seq.split = spec.split;
  seq.group = spec.group;
  seq.fps = spec.fps;
  seq.time = Tensor::empty({T}, Dtype::f64);
  double* tt = seq.time.data<double>();
  for (std::int64_t i = 0; i < T; ++i) tt[i] = static_cast<double>(i) / spec.fps;
  seq.clean = to_tensor(W, T, C);
  if (spec.store_visemes) seq.visemes = std::move(vis);
  if (spec.noisy) {
    Generator tg(g.next_u64());
    const TrackerParams tp = sample_tracker_params(tg, spec.tracker);
    seq.noisy = apply_tracker(rig, seq.clean, spec.fps, tp, tg);
  }
  return seq;
}

namespace {

// --- the tracker's failures, in the order of simulator.h's list ------------------------------

// A take as the tracker reads it: weights [T, C], frame-major, in double until the output.
struct Reading {
  std::int64_t T, C;
  double fps, dt;  // dt = 1 / fps
  std::vector<double> w;

  Reading(std::int64_t frames, std::int64_t channels, double rate)
      : T(frames), C(channels), fps(rate), dt(1.0 / rate), w(static_cast<std::size_t>(frames * channels)) {}
  double seconds() const { return T * dt; }
  double& at(std::int64_t i, std::int64_t k) { return w[i * C + k]; }
  double at(std::int64_t i, std::int64_t k) const { return w[i * C + k]; }
};

// How many times a failure of `per_minute` happens in a take: the expected count, rounded
// down or up at random so that its mean stays the expected count.
int event_count(double per_minute, double seconds, Generator& g) {
  return static_cast<int>(std::floor(per_minute * seconds / 60.0 + g.uniform()));
}

// Cross-talk: a shape the tracker confuses with another leaks into it (source → target, gain).
struct Leak {
  std::int64_t from, to;
  double gain;
};

std::vector<Leak> sample_crosstalk(const Ch& c, double crosstalk, Generator& g) {
  std::vector<Leak> leaks;
  auto leak = [&](std::int64_t a, std::int64_t b, double lo, double hi) {
    if (a >= 0 && b >= 0) leaks.push_back({a, b, crosstalk * g.uniform(lo, hi)});
  };
  leak(c.jaw, c.funnel, 0.1, 0.25);
  leak(c.jaw, c.lowerDownL, 0.05, 0.15);
  leak(c.jaw, c.lowerDownR, 0.05, 0.15);
  leak(c.pucker, c.funnel, 0.1, 0.3);
  leak(c.blinkL, c.squintL, 0.1, 0.25);
  leak(c.blinkR, c.squintR, 0.1, 0.25);
  leak(c.blinkL, c.blinkR, 0.05, 0.15);
  leak(c.blinkR, c.blinkL, 0.05, 0.15);
  leak(c.smileL, c.squintL, 0.05, 0.2);
  leak(c.smileR, c.squintR, 0.05, 0.2);
  leak(c.browInnerUp, c.browOuterL, 0.1, 0.25);
  leak(c.browInnerUp, c.browOuterR, 0.1, 0.25);
  leak(c.close, c.pressL, 0.05, 0.2);
  leak(c.close, c.pressR, 0.05, 0.2);
  return leaks;
}

// The tracker's response to each shape is the same curve on every take (a solver's bias,
// which a cleaner can learn): x → (1 − gain_loss·u) x^γ, log γ ~ N(0, response_spread),
// u ~ U(0, 1) fixed per channel; only the size of the gain loss varies from take to take.
// The eyelids are compressed to eye_cap, the other shapes to face_cap.
struct ShapeResponse {
  std::vector<double> gamma, gain, cap;
};

ShapeResponse shape_response(const Ch& c, std::int64_t C, const TrackerParams& p) {
  ShapeResponse r{std::vector<double>(C), std::vector<double>(C), std::vector<double>(C, p.face_cap)};
  for (std::int64_t k : {c.blinkL, c.blinkR})
    if (k >= 0) r.cap[k] = p.eye_cap;
  Generator fixed(0x7472616b6572ULL);
  for (std::int64_t k = 0; k < C; ++k) {
    r.gamma[k] = std::exp(p.response_spread * fixed.normal());
    r.gain[k] = 1.0 - p.gain_loss * fixed.uniform();
  }
  return r;
}

// Each frame's shapes as the solver reads them: the response curve, the cross-talk, then the
// gain loss and the compression (cap·tanh(x / cap)).
Reading read_shapes(const Tensor& clean, double fps, const ShapeResponse& r, const std::vector<Leak>& leaks) {
  Reading y(clean.size(0), clean.size(1), fps);
  const std::int64_t C = y.C;
  const float* x = clean.data<float>();
  for (std::int64_t i = 0; i < y.T; ++i) {
    const float* xi = x + i * C;
    double* yi = y.w.data() + i * C;
    for (std::int64_t k = 0; k < C; ++k) yi[k] = std::pow(static_cast<double>(xi[k]), r.gamma[k]);
    for (const Leak& l : leaks) yi[l.to] += l.gain * xi[l.from];
    for (std::int64_t k = 0; k < C; ++k) yi[k] = r.cap[k] * std::tanh(std::max(0.0, r.gain[k] * yi[k]) / r.cap[k]);
  }
  return y;
}

// Lag (linear interpolation of a delay) and a first-order low-pass.
Reading lag_and_low_pass(const Reading& y, const TrackerParams& p) {
  Reading z = y;
  const double lag = p.lag_s * y.fps;
  const double alpha = 1.0 - std::exp(-y.dt / p.tau_s);
  for (std::int64_t i = 0; i < y.T; ++i) {
    const double src = std::max(0.0, static_cast<double>(i) - lag);
    const std::int64_t a = static_cast<std::int64_t>(std::floor(src));
    const std::int64_t b = std::min(a + 1, y.T - 1);
    const double f = src - static_cast<double>(a);
    for (std::int64_t k = 0; k < y.C; ++k) {
      const double v = (1 - f) * y.at(a, k) + f * y.at(b, k);
      z.at(i, k) = i == 0 ? v : z.at(i - 1, k) + alpha * (v - z.at(i - 1, k));
    }
  }
  return z;
}

// The take's neutral read as a pose (a constant per channel) and a slow drift: one sinusoid
// per channel, random period and phase.
void add_offset_and_drift(Reading& z, const TrackerParams& p, Generator& g) {
  for (std::int64_t k = 0; k < z.C; ++k) {
    const double amp = g.uniform(0.3, 1.0) * p.drift_amp, period = g.uniform(10.0, 60.0), phase = g.uniform(0.0, 2 * kPi);
    const double offset = p.offset * g.normal();
    for (std::int64_t i = 0; i < z.T; ++i) z.at(i, k) += offset + amp * std::sin(2 * kPi * i * z.dt / period + phase);
  }
}

// Spurious activations: a shape the face does not make, raised for a while.
void add_spurious_activations(Reading& z, double per_minute, Generator& g) {
  const double seconds = z.seconds();
  const int spurious = event_count(per_minute, seconds, g);
  for (int s = 0; s < spurious; ++s) {
    const double len = g.uniform(0.3, 2.0), amp = g.uniform(0.05, 0.3), start = g.uniform(-len, seconds);
    const std::int64_t k = static_cast<std::int64_t>(g.below(static_cast<std::uint64_t>(z.C)));
    const std::int64_t a = std::max<std::int64_t>(0, static_cast<std::int64_t>(start * z.fps));
    const std::int64_t b = std::min<std::int64_t>(z.T, static_cast<std::int64_t>((start + len) * z.fps) + 1);
    for (std::int64_t i = a; i < b; ++i) {
      const double u = (i * z.dt - start) / len;  // 0 .. 1 over the activation
      if (u > 0 && u < 1) z.at(i, k) += amp * 0.5 * (1 - std::cos(2 * kPi * u));
    }
  }
}

// Occlusions: the lower face or the whole face lost for a while, frozen at the frame before
// or dropped to neutral.
void occlude(Reading& z, const std::vector<std::int64_t>& lower_face, double per_minute, Generator& g) {
  const double seconds = z.seconds();
  const int occlusions = event_count(per_minute, seconds, g);
  std::vector<std::int64_t> whole_face(static_cast<std::size_t>(z.C));
  for (std::int64_t k = 0; k < z.C; ++k) whole_face[k] = k;
  for (int o = 0; o < occlusions; ++o) {
    const double len = g.uniform(0.2, 3.0);
    const std::int64_t a = static_cast<std::int64_t>(g.uniform(0.0, std::max(0.0, seconds - len)) * z.fps);
    const std::int64_t b = std::min(z.T, a + std::max<std::int64_t>(1, static_cast<std::int64_t>(len * z.fps)));
    const bool frozen = g.bernoulli(0.5);
    const std::vector<std::int64_t>& chans = g.uniform() < 0.5 ? lower_face : whole_face;
    for (std::int64_t i = a; i < b; ++i)
      for (std::int64_t k : chans) z.at(i, k) = frozen && a > 0 ? z.at(a - 1, k) : 0.0;
  }
}

// Held frames: the tracker misses a camera frame and repeats its last output (the output of
// a held frame is the frame before it, jitter included: jittered_output fills them in).
std::vector<bool> sample_held_frames(std::int64_t T, double seconds, double per_minute, Generator& g) {
  std::vector<bool> held(static_cast<std::size_t>(T), false);
  const int holds = event_count(per_minute, seconds, g);
  for (int h = 0; h < holds && T > 1; ++h) {
    const std::int64_t a = 1 + static_cast<std::int64_t>(g.below(static_cast<std::uint64_t>(T - 1)));
    // The bound is drawn again at each test of the loop: the corpus depends on those draws.
    for (std::int64_t i = a; i < std::min(T, a + 1 + static_cast<std::int64_t>(g.below(2))); ++i) held[i] = true;
  }
  return held;
}

// Impulsive spikes: one shape pushed up or down for 1–3 frames.
void add_spikes(Reading& z, double per_minute, Generator& g) {
  const int spikes = event_count(per_minute, z.seconds(), g);
  for (int s = 0; s < spikes; ++s) {
    const std::int64_t a = static_cast<std::int64_t>(g.below(static_cast<std::uint64_t>(z.T)));
    const std::int64_t len = 1 + static_cast<std::int64_t>(g.below(3));
    const std::int64_t k = static_cast<std::int64_t>(g.below(static_cast<std::uint64_t>(z.C)));
    const double amp = g.uniform(0.2, 0.6) * (g.bernoulli(0.7) ? 1.0 : -1.0);
    for (std::int64_t i = a; i < std::min(z.T, a + len); ++i) z.at(i, k) += amp;
  }
}

// The output: jitter added (Gaussian, correlated over jitter_tau_s, since a tracker's noise is
// not white at a high frame rate; its stationary std p.jitter at any rate), clamped to
// [0, 1], and the held frames repeating the output before them.
Tensor jittered_output(const Reading& z, const std::vector<bool>& held, const TrackerParams& p, Generator& g) {
  const std::int64_t T = z.T, C = z.C;
  const double rho = p.jitter_tau_s > 0 ? std::exp(-z.dt / p.jitter_tau_s) : 0.0, fresh = std::sqrt(1 - rho * rho);
  std::vector<double> e(C, 0.0);
  for (std::int64_t k = 0; k < C; ++k) e[k] = p.jitter * g.normal();
  Tensor out = Tensor::empty({T, C});
  float* o = out.data<float>();
  for (std::int64_t i = 0; i < T; ++i)
    for (std::int64_t k = 0; k < C; ++k) {
      if (i > 0) e[k] = rho * e[k] + fresh * p.jitter * g.normal();
      o[i * C + k] = held[i] ? o[(i - 1) * C + k] : static_cast<float>(std::clamp(z.at(i, k) + e[k], 0.0, 1.0));
    }
  return out;
}

}  // namespace

Tensor apply_tracker(const Rig& rig, const Tensor& clean, double fps, const TrackerParams& p, Generator& g) {
  if (clean.rank() != 2 || clean.size(1) != rig.num_channels())
    fail("[synth] tracker: clean must be [T, {}], got {}", rig.num_channels(), clean.shape().str());
  const Ch c(rig);
  // The failures in the order of their draws from g (the order of the draws is the corpus: keep it).
  const std::vector<Leak> leaks = sample_crosstalk(c, p.crosstalk, g);
  const Reading shapes = read_shapes(clean, fps, shape_response(c, clean.size(1), p), leaks);
  Reading z = lag_and_low_pass(shapes, p);
  add_offset_and_drift(z, p, g);
  add_spurious_activations(z, p.spurious_rate, g);
  occlude(z, rig.channels_in(FaceGroup::lower_face), p.occlusion_rate, g);
  const std::vector<bool> held = sample_held_frames(z.T, z.seconds(), p.hold_rate, g);
  add_spikes(z, p.spike_rate, g);
  return jittered_output(z, held, p, g);
}

Dataset synthesize_preset(const std::string& preset, std::uint64_t seed,
                          const std::function<void(const std::string&)>& progress, TrackerModel tracker) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  int actors, perf_seqs, speakers, sentences_per_speaker, sentences_per_seq;
  std::int64_t perf_frames;
  if (preset == "demo") {
    actors = 4, perf_seqs = 4, perf_frames = 4 * 1500, speakers = 4, sentences_per_speaker = 5, sentences_per_seq = 1;
  } else if (preset == "thesis") {
    actors = 8, perf_seqs = 56, perf_frames = 286000, speakers = 14, sentences_per_speaker = 40, sentences_per_seq = 1;
  } else {
    fail("[synth] unknown preset '{}' (expected demo or thesis)", preset);
  }
  const Rig rig = standard_rig();
  Dataset ds;
  ds.channels = rig.channel_names();
  ds.rig = rig.to_data();
  Generator master(seed);
  auto split_of = [](int subject, int subjects) {
    return subject == subjects - 2 ? "val" : subject == subjects - 1 ? "test" : "train";
  };

  // performance set: frame counts drawn around the mean, rescaled to the exact total
  std::vector<SubjectStyle> actor_style(actors);
  for (auto& s : actor_style) s = sample_subject_style(master);
  std::vector<double> share(perf_seqs);
  double total = 0.0;
  for (double& s : share) total += (s = master.uniform(0.7, 1.3));
  std::int64_t assigned = 0;
  // thesis: mostly 120 fps, some 60 and a few 30 (≈ 50 minutes for 286 000 frames); demo: one of each
  auto rate_of = [&](int q) {
    if (preset == "demo") return std::array<double, 4>{30.0, 60.0, 120.0, 30.0}[q % 4];
    const int r = q % 20;
    return r == 0 ? 30.0 : (r % 5 == 0 ? 60.0 : 120.0);
  };
  for (int q = 0; q < perf_seqs; ++q) {
    SequenceSpec spec;
    const int a = q % actors;
    spec.id = fmt::format("perf_a{:02d}_{:03d}", a + 1, q + 1);
    spec.subject = fmt::format("actor{:02d}", a + 1);
    spec.split = split_of(a, actors);
    spec.group = "performance";
    spec.fps = rate_of(q);
    spec.sentences = 0;
    spec.frames = q + 1 < perf_seqs ? static_cast<std::int64_t>(std::llround(perf_frames * share[q] / total)) : perf_frames - assigned;
    assigned += spec.frames;
    spec.store_visemes = false;
    spec.tracker = tracker;
    ds.sequences.push_back(simulate_sequence(rig, actor_style[a], spec, master.next_u64()));
    if (preset == "thesis" && (q + 1) % 8 == 0)
      say(fmt::format("performance: {}/{} sequences, {} frames", q + 1, perf_seqs, assigned));
  }

  // speech set: one sequence per sentence, visemes stored
  for (int s = 0; s < speakers; ++s) {
    const SubjectStyle style = sample_subject_style(master);
    for (int k = 0; k < sentences_per_speaker; k += sentences_per_seq) {
      SequenceSpec spec;
      spec.id = fmt::format("speech_s{:02d}_{:03d}", s + 1, k + 1);
      spec.subject = fmt::format("speaker{:02d}", s + 1);
      spec.split = split_of(s, speakers);
      spec.group = "speech";
      spec.fps = 25.0;
      spec.sentences = sentences_per_seq;
      spec.tracker = tracker;
      ds.sequences.push_back(simulate_sequence(rig, style, spec, master.next_u64()));
    }
    if (preset == "thesis") say(fmt::format("speech: {}/{} subjects", s + 1, speakers));
  }
  return ds;
}

}  // namespace mograd::synth
