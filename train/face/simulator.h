#pragma once
// `mograd synth`: a procedural face-animation simulator standing in for the thesis corpora
// (THESIS.md ch. 3). Everything is a function of continuous time, sampled at each sequence's
// frame rate, and deterministic for a seed (tensor/random.h Generator only).
//
// Clean track (blendshape weights of standard_rig(), all in [0, 1]):
//   speech      sentences of 5–18 words of 1–3 syllables (onset p 0.8, coda p 0.35); vowels
//               70–200 ms (× 1.25 when stressed), consonants 45–120 ms, all ÷ speech rate;
//               word pauses (p = 0.15, 120–350 ms), sentence pauses (0.35–1.0 s); each phone
//               maps to one of the 18 visemes of Table 6.1 and to a mouth target; targets are
//               blended by Cohen–Massaro-style dominance functions (Gaussian in time, width
//               0.4 × phone length in [35, 150] ms, viseme-dependent strength: M/B/P 3, F/V 2,
//               W 1.3, vowels 1, G/K and L/N/T/D 0.35–0.4 — so those coarticulate most).
//               M/B/P: lips are brought to contact exactly — mouthPress 0.9, lip-parting shapes
//               (funnel, lowerDown, upperUp, shrugUpper) × 0.2, then mouthClose solved from the
//               rig so that lip_gap_mid = 0 over the phone, with 80 ms smooth ramps either side
//               (mouthClose stays ≲ jawOpen, ARKit-style). F/V roll and raise the lower lip.
//               The viseme of every frame is stored (the phone covering it, sil in pauses).
//   blinks      renewal process at the subject's rate (10–25 / min, min gap 0.3 s), duration
//               100–400 ms, fast close (30 %) — 0–30 ms hold at full closure — slower open;
//               83 % full blinks of both eyes, 13 % half-blinks (depth 0.35–0.7), 4 % winks.
//   expressions emotion segments of 2–8 s (neutral, happy, sad, surprise, angry, disgust,
//               fear), intensity 0.3–1 × expressiveness, smoothstep transitions 0.4–1.5 s;
//               brows pulse (browInnerUp / browOuterUp) on stressed syllables.
//   micro       3 sinusoids per channel, 0.1–1.5 Hz, 0.002–0.01 amplitude.
//   subject     amplitude 0.75–1.25, speech rate 0.8–1.25, blink rate 10–25 / min,
//               asymmetry 0–0.15 (left × (1 + a), right × (1 − a), random side),
//               expressiveness 0.3–1.
//
// Noisy twin (tracker model, parameters drawn per sequence, see TrackerParams; two models,
// TrackerModel, documented with their calibration in docs/tracker-models.md):
//   fixed per-channel response (x^γ) and cross-talk → gain loss → amplitude compression
//   (cap·tanh(x / cap)) → lag → first-order low-pass → per-take offset and slow drift →
//   spurious activations → occlusions (frozen or neutral) → held (dropped) frames →
//   impulsive spikes → correlated jitter → clamp [0, 1].
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "tensor/random.h"
#include "train/data/sequence.h"
#include "train/face/rig.h"
#include "train/face/visemes.h"

namespace mograd::synth {

using mograd::kNumVisemes;  // the classes of train/face/visemes.h
using mograd::kVisemeSil;
using mograd::kVisemeFV;
using mograd::kVisemeMBP;
const char* viseme_name(int viseme);

struct SubjectStyle {
  double amplitude = 1.0;       // speech articulation scale, 0.75–1.25
  double speech_rate = 1.0;     // phones per second scale, 0.8–1.25
  double blink_rate = 17.0;     // blinks per minute, 10–25
  double asymmetry = 0.05;      // signed, |a| ≤ 0.15: left × (1 + a), right × (1 − a)
  double expressiveness = 0.6;  // emotion intensity and brow emphasis scale, 0.3–1
};
SubjectStyle sample_subject_style(Generator& gen);

// One tracker failure per field. Drawn per sequence from the ranges of a TrackerModel
// (sample_tracker_params); the defaults are the identity but for none of them.
struct TrackerParams {
  double response_spread = 0.0;  // std of log γ of the response x → x^γ, fixed per channel for
                                 // every take (a solver's bias, which a cleaner can learn)
  double crosstalk = 1.0;        // scale of the cross-talk table (jaw → funnel, blink → squint, …)
  double gain_loss = 0.0;        // per-channel gain 1 − gain_loss·u, u ~ U(0, 1) fixed per channel
                                 // for every take: amplitude lost
  double eye_cap = 0.6;          // eyelid compression: blink 1 → cap·tanh(1/cap) (flattened blinks)
  double face_cap = 0.8;         // other channels (flattened closures and extremes)
  double lag_s = 0.03;           // pure delay
  double tau_s = 0.04;           // first-order low-pass time constant
  double offset = 0.0;           // std of a per-channel constant: the take's neutral read as a pose
  double drift_amp = 0.04;       // slow drift per channel, periods 10–60 s
  double spurious_rate = 0.0;    // per minute: a random shape raised 0.05–0.3 for 0.3–2 s
  double occlusion_rate = 2.0;   // per minute, 0.2–3 s, 50 % frozen / 50 % neutral
  double hold_rate = 0.0;        // per minute: 1–2 frames repeat the one before (dropped frames)
  double spike_rate = 5.0;       // per minute: outliers of 1–3 frames, amplitude 0.2–0.6
  double jitter = 0.008;         // Gaussian std (stationary, at any frame rate)
  double jitter_tau_s = 0.0;     // its correlation time (0: white)
};

// The tracker a noisy twin imitates.
//   thesis  the thesis's performance corpus: a commercial video tracker whose output is far
//           from the animator's ground truth (Table 4.1: raw test MSE 0.0173, smoothing gains
//           0–3.5 %), flattened blinks and closures, jitter and outliers
//   arkit   an iPhone's ARKit face tracking as Live Link Face streams it: close to the face,
//           little jitter, blinks that cross 0.5 with the wrong depth, holds when tracking is
//           lost
enum class TrackerModel { thesis, arkit };
const char* tracker_model_name(TrackerModel model);      // "thesis", "arkit"
TrackerModel parse_tracker_model(std::string_view name);  // throws on an unknown name
TrackerParams sample_tracker_params(Generator& gen, TrackerModel model = TrackerModel::thesis);

struct SequenceSpec {
  std::string id, subject, split, group = "speech";
  double fps = 25.0;
  // speech: `sentences` sentences (duration follows from them, 0.3–0.8 s silence at both
  // ends); performance (sentences == 0): exactly `frames` frames of talk bursts and silences.
  int sentences = 1;
  std::int64_t frames = 0;
  bool store_visemes = true;
  bool noisy = true;
  TrackerModel tracker = TrackerModel::thesis;
};

// One clean (and noisy) sequence for a subject; the same (style, spec, seed) gives the
// same sequence.
Sequence simulate_sequence(const Rig& rig, const SubjectStyle& style, const SequenceSpec& spec, std::uint64_t seed);

// The tracker model on a clean [T, C] track sampled at `fps` (channels of `rig`).
Tensor apply_tracker(const Rig& rig, const Tensor& clean, double fps, const TrackerParams& params, Generator& gen);

// "demo" (a few minutes) or "thesis" (performance set ≈ 286 000 frames at 30/60/120 fps,
// 8 actors; speech set 14 subjects × 40 sentences at 25 fps). Split by subject.
Dataset synthesize_preset(const std::string& preset, std::uint64_t seed,
                          const std::function<void(const std::string&)>& progress = {},
                          TrackerModel tracker = TrackerModel::thesis);

}  // namespace mograd::synth
