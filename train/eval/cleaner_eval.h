#pragma once
// Scoring the chapter 4 cleaner and its baselines on held-out sequences (`mograd eval
// cleaner`): MSE and MAE against the clean track over every frame and channel (pooled
// over sequences, as the thesis's Tables 4.1/4.2), blink closure rates on the rig's eyelid
// distances, the error per frame rate, and drift over a long sequence.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/eval/closure.h"
#include "train/face/rig.h"
#include "train/models/cleaner.h"

namespace mograd {

// A way to turn a noisy track into a clean one.
struct CleanerMethod {
  std::string name;   // the JSON method name: "raw", "exp_0.3", "gauss_5", "fc_clip", "ours", ...
  std::string label;  // as the thesis's table prints it: "Exponential (γ: 0.3)"
  std::string table;  // "4.1" or "4.2" (a method may be in both: it is listed in each)
  double thesis_mse;  // the thesis's figure, NaN when it gives none
  std::function<Tensor(const Sequence&)> run;  // → [T, C]
};

struct MethodScore {
  const CleanerMethod* method = nullptr;
  double mse = 0, mae = 0;
  ClosureCounts blinks;  // eyelid closures, both eyes (empty without a rig)
  double seconds = 0;    // to run the method over every sequence
};

// Every method on every sequence. `rig` (the dataset's, or null) gives the eyelid
// distances; a frame is a blink when an eyelid gap is under kEyelidClosedCm.
std::vector<MethodScore> score_methods(const std::vector<Sequence>& sequences, const std::vector<CleanerMethod>& methods,
                                       const Rig* rig);

// The same content at several frame rates: each sequence recorded at the highest native
// rate among `sequences` is resampled to every rate of `rates` (down-sampling, so every
// frame is a real capture instant), then cleaned by `model`.
struct RateScore {
  double fps = 0;
  double mse = 0, raw_mse = 0;
  std::int64_t frames = 0;
};
std::vector<RateScore> score_frame_rates(Cleaner& model, const std::vector<Sequence>& sequences,
                                         const std::vector<double>& rates);

// Drift: the error of the last `window_s` seconds of a long sequence over that of its first.
struct DriftScore {
  double minutes = 0, first_mse = 0, last_mse = 0;
  double raw_last_mse = 0;  // the raw input's over the last window: what the last minute must beat
  double ratio() const { return last_mse / first_mse; }
};
DriftScore measure_drift(Cleaner& model, const Sequence& sequence, double window_s = 60.0);

// The cleaner as a method: `clip` clamps its output to [0, 1]; `format` bf16 streams bf16 weights.
std::function<Tensor(const Sequence&)> cleaner_method(Cleaner& model, bool clip, WeightFormat format = WeightFormat::f32);

}  // namespace mograd
