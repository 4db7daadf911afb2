#pragma once
// Scoring gap fillings (`mograd eval inpaint`, chapter 6): each window of the test split
// loses one run of frames (an occlusion), a method fills it, and the fill is compared with
// the truth inside the gap only:
//   MSE            over the gap's frames and channels, pooled over the gaps;
//   motion ratios  per channel, the RMS of the fill's frame-to-frame velocity (first
//                  differences) and acceleration (second differences) strictly inside the
//                  gap over the truth's, pooled over the gaps; summarised as the mean over
//                  channels (1 = real motion's energy, 0 = frozen) and as the mean
//                  |log ratio| (0 = matched, whichever way a channel misses). Interpolation's
//                  flatness shows as an acceleration ratio near 0;
//   closure rates  eyelid and lip closures starting inside the gap, per minute of gap
//                  (rig distances below kEyelidClosedCm / kLipContactCm, both eyes averaged);
//   bilabials      each run of kVisemeMBP frames inside the gap is a case, closed when the
//                  fill's lip_gap_mid falls below kLipContactCm somewhere in the run.
#include <cstdint>
#include <vector>

#include "tensor/random.h"
#include "train/data/motion_energy.h"
#include "train/data/sequence.h"
#include "train/data/windows.h"
#include "train/eval/gap_interpolation.h"
#include "train/face/rig.h"
#include "train/models/inpaint_training.h"

namespace mograd {

struct GapCase {
  Window window;  // into the sequences the cases were placed on
  FrameGap gap;   // relative to the window's first frame
};

// Consecutive non-overlapping windows of `frames` over `sequences`, each with `per_window`
// cases of one gap of `gap_frames`, each at its own start drawn uniformly (Generator(seed))
// among those that leave the two kept frames either side that cubic interpolation reads.
// Too short a window is an error. A take shorter than `frames` is one padded window
// (make_padded_windows) whose gaps lie inside its real frames; one too short to hold a gap
// and its kept frames gives no case. Every score reads the gap alone, so padding never
// counts. More cases per window fill more gaps of the same test takes: counts as rare as
// blinks in the gaps (a few dozen with one per window) get a smaller sampling error.
std::vector<GapCase> place_gaps(const std::vector<Sequence>& sequences, std::int64_t frames, std::int64_t gap_frames,
                                std::uint64_t seed, std::int64_t per_window = 1);

// The window's clean track, [frames, C] float32 (padded as make_batch pads).
Tensor window_truth(const std::vector<Sequence>& sequences, const GapCase& c, std::int64_t frames);

struct GapScore {
  double mse = 0;
  MotionRatio velocity, acceleration;
  double blinks_per_minute = 0, lip_closures_per_minute = 0;  // NaN without a rig
  std::int64_t bilabials = 0, bilabials_closed = 0;           // 0 without visemes or a rig
  double bilabial_share() const;  // NaN without cases
};

// `fills[i]` is case i's window filled by a method ([frames, C]; only its gap is read).
// `rig` (or null) gives the closure distances; `fps` the gap's minutes.
GapScore score_gap_fills(const std::vector<Sequence>& sequences, const std::vector<GapCase>& cases,
                         const std::vector<Tensor>& fills, std::int64_t frames, const Rig* rig, double fps);

// The generator's fill of every case (its guidance built as in training, keyframes drawn
// from `gen`), recomposed: the truth outside the gap. `controls` as make_inpaint_inputs.
std::vector<Tensor> generator_gap_fills(InpaintGenerator& generator, InpaintGuide guide,
                                        const std::vector<Sequence>& sequences, const std::vector<GapCase>& cases,
                                        std::int64_t frames, const DistanceMap& controls, Generator& gen);

// Each case's real-detail fill (real_detail_gap_fill of `truth[i]`, the case's window): the
// donor a stretch of one of `donors` (the training takes, so the test's own motion is never
// read) as long as the gap, with a kept frame either side, drawn uniformly over all such
// stretches (Generator(seed)). Empty when no donor is long enough.
std::vector<Tensor> real_detail_gap_fills(const std::vector<Sequence>& donors, const std::vector<GapCase>& cases,
                                          const std::vector<Tensor>& truth, std::uint64_t seed);

// How far apart two fills of the same cases are inside the gaps: the mean absolute
// difference over the gaps' frames and channels. Two noise draws of the generator give its
// diversity (0 for a deterministic fill such as an interpolation); the truth against linear
// interpolation, how far real motion departs from the plainest fill, the scale to read it on.
double mean_gap_difference(const std::vector<GapCase>& cases, const std::vector<Tensor>& a, const std::vector<Tensor>& b);

}  // namespace mograd
