#pragma once
// Closure detection (blinks, lip contact), the thesis's measure of whether a method keeps
// the face's most telling motion (ch. 4 Fig. 4.3, ch. 5 Fig. 5.10).
//
// A frame is *closed* when a distance of the rig (cm) is below a threshold: the truth's
// closed frames are the positives, and a method detects a closure when its own distance on
// that frame is below the same threshold.
//   TPR = closed in both / closed in the truth      (closures kept)
//   FPR = closed in the method only / open in the truth   (closures invented)
// Sweeping the threshold gives Fig. 5.10's curves.
#include <cstdint>
#include <iterator>
#include <span>
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

// Defaults for the standard rig: the eyelids are 1 cm apart at rest and ~0.05 cm in a full
// blink, so a quarter of the opening is a blink; lips within 1 mm touch.
inline constexpr double kEyelidClosedCm = 0.25;
inline constexpr double kLipContactCm = 0.1;

// The standard rig's distances (train/face/rig.cpp) whose closures are counted: the blinks
// of both eyes and the contact of the lips.
inline constexpr const char* kEyelidGapDistances[] = {"eyelid_gap_right", "eyelid_gap_left"};
inline constexpr const char* kLipGapDistance = "lip_gap_mid";

struct ClosureCounts {
  std::int64_t true_pos = 0, false_neg = 0, false_pos = 0, true_neg = 0;

  void add(const ClosureCounts& other);
  std::int64_t positives() const { return true_pos + false_neg; }
  std::int64_t negatives() const { return false_pos + true_neg; }
  double tpr() const;  // NaN without positives
  double fpr() const;  // NaN without negatives
};

// Counts over frames, on column `column` of two [T, D] float32 distance tracks (as
// Rig::distances gives them).
ClosureCounts count_closures(const Tensor& truth, const Tensor& method, std::int64_t column, double threshold_cm);

// The same for each threshold of `thresholds` (one pass over the frames per threshold).
std::vector<ClosureCounts> closure_curve(const Tensor& truth, const Tensor& method, std::int64_t column,
                                         const std::vector<double>& thresholds);

// The truth's closed frames of `column` split by the length of the closure (the run of
// closed frames) each belongs to: bucket k holds runs of [kClosureLengths[k], kClosureLengths[k+1])
// frames, the last every longer run. Only the positives are counted (TPR per bucket): a
// method that smooths loses the short closures first, which a pooled TPR hides when the
// data's closures are long.
inline constexpr std::int64_t kClosureLengths[] = {1, 3, 6, 11};
inline constexpr std::size_t kClosureLengthBuckets = std::size(kClosureLengths);
std::vector<ClosureCounts> closures_by_length(const Tensor& truth, const Tensor& method, std::int64_t column,
                                              double threshold_cm);

// Closures of `column` of a [T, D] float32 distance track that begin on a frame t >= 1 with
// inside[t] != 0 (T values): closed there, open on the frame before. How many blinks or lip
// contacts a fill makes inside its gaps, where frame-wise TPR cannot judge a fill whose
// closures are real but fall elsewhere than the truth's.
std::int64_t closure_onsets(const Tensor& distances, std::int64_t column, double threshold_cm,
                            std::span<const float> inside);

}  // namespace mograd
