#pragma once
// The robustness test of ch. 5.3.3: control curves no real face produced (a mouth opened
// beyond anything in the data, a closure held open, eyelids asked to cross, the salt and
// pepper of stage 2), and how many output frames stop being a plausible face.
//
// A frame is implausible when any of:
//   out of range  a channel leaves the training data's range by more than kRangeMargin
//   lips crossed  an inner-lip gap (the rig's lip_gap_* distances) below −kCrossingCm:
//                 the upper lip through the lower one
//   lids crossed  an eyelid gap (eyelid_gap_*) below −kCrossingCm
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tensor/random.h"
#include "tensor/tensor.h"
#include "train/models/editing_layout.h"

namespace mograd {

inline constexpr double kRangeMargin = 0.15;  // blendshape weight: 15 % of a full activation
inline constexpr double kCrossingCm = 0.05;   // half a millimetre

struct Plausibility {
  std::int64_t frames = 0, implausible = 0;
  std::int64_t out_of_range = 0, lips_crossed = 0, lids_crossed = 0;  // frames, by reason (may overlap)
  void add(const Plausibility& other);
  double share() const;  // implausible / frames (NaN without frames)
};

// weights [T, C] float32 in the layout's channels.
Plausibility check_plausibility(const EditingLayout& layout, const Tensor& weights);

struct Scenario {
  std::string name, description;
  // Changes the control distances [T, D] of a take in place; `gen` for random ones.
  std::function<void(Tensor& distances, const EditingLayout& layout, Generator& gen)> apply;
};

// unedited, mouth_x2.5, mouth_held_open, mouth_wide_and_open, eyelids_cross, salt_and_pepper
// (see the .cpp): all but the last are edits the autoencoder never saw in training.
const std::vector<Scenario>& robustness_scenarios();

}  // namespace mograd
