#pragma once
// The inpainting GAN's validation (`mograd train inpaint`, every epoch): the val split's
// windows, masks (and guidance) drawn from a fixed seed so that epochs compare, filled by
// the generator in evaluation mode, or by linear interpolation, the fill to beat; and the
// checkpoint selection that scores those figures.
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/data/windows.h"
#include "train/face/distance_map.h"
#include "train/face/rig.h"
#include "train/models/inpaint_gan.h"
#include "train/models/inpaint_inputs.h"

namespace mograd {

// A fill's validation figures over the erased frames: the error of L_feat's form, the
// velocity error (the mean over channels of |log| of the fills' RMS step over the truth's,
// steps strictly inside erased runs; 0 = moves as much as the truth), L_marg
// (marginal_loss.h: how far the fills' values and steps are distributed from the truth's,
// timing aside; 0 = alike), and the closures that begin on erased frames, the fills' and the
// truth's: blinks (per eye, averaged over the two) and lip contacts (closure.h's thresholds;
// NaN when the rig lacks eyelid_gap_right, eyelid_gap_left or lip_gap_mid).
struct InpaintValidation {
  double error = NAN, velocity_log_error = NAN, marginal = NAN;
  double blinks = NAN, truth_blinks = NAN, lip_closures = NAN, truth_lip_closures = NAN;
  // Each window's share of the error: its error summed over its erased frames, in the
  // windows' order (the masks' seed makes it the same windows and frames for every fill);
  // error = their sum / erased_frames.
  std::vector<double> window_errors;
  double erased_frames = 0;

  // The fills' count over the truth's (1 = the real rate; NaN when the truth has none).
  double blink_ratio() const;
  double lip_closure_ratio() const;
  // The mean over blinks and lip closures of |log((fills' + 1) / (truth's + 1))|: 0 when the
  // fills close as often as the truth, log(n + 1) for a fill that never closes where the truth
  // closes n times; the +1 keeps a fill without closures finite, and ranked by how many it misses.
  double closure_log_error() const;
};

// Which epoch's checkpoint is the best (mograd's; the thesis does not say):
//   error             the lowest validation error;
//   error+velocity    the lowest sum of the two validation figures, each over linear
//                     interpolation's on the same masks (linear scores 2): what eval inpaint's
//                     verdicts weigh, the gap MSE and how the fills move, with neither able to
//                     buy the other for free. An error-only choice favours the early, still
//                     fills that sit near the mean.
//   error+marginal    the same with L_marg in place of the velocity error: it weighs the
//                     fills' whole distribution (the blinks and closures too, which a mean
//                     speed barely sees), and favours the later epochs in which they appear.
//   lifelike          an epoch whose validation error is below linear interpolation's scores
//                     its velocity error plus its closure log error, each over linear's (a
//                     fill that moves and closes as a line does scores 2); any other epoch
//                     2 + its error over linear's, so linear itself scores 3. Linear's error is
//                     the bar a fill must clear, and among those that clear it the one whose
//                     blinks and lip contacts come as often as the truth's is kept. The fills'
//                     life grows through a training while their error rises towards linear's
//                     (each closure in the wrong place costs error), so the epoch kept is often
//                     one whose error is barely below linear's: clearly_below says whether the
//                     margin is more than the validation windows' noise. It needs the rig's
//                     closure distances (closure_distances).
enum class InpaintSelection { error, error_and_velocity, error_and_marginal, lifelike };
// "error", "error+velocity", "error+marginal", "lifelike"
const char* inpaint_selection_name(InpaintSelection s);
InpaintSelection parse_inpaint_selection(const std::string& name);  // throws on another
// Whether v's error is below linear's by more than two standard errors of the mean of the
// windows' paired differences (window_errors, the same windows in both): whether a fill that
// beats the line on the validation split may be expected to on other takes. Without
// per-window errors (fewer than 2, or not paired), v.error < linear.error.
bool clearly_below(const InpaintValidation& v, const InpaintValidation& linear);
// Lower is better; selection_score(s, linear, linear) is linear interpolation's own.
double selection_score(InpaintSelection s, const InpaintValidation& v, const InpaintValidation& linear);

// eyelid_gap_right, eyelid_gap_left and lip_gap_mid of `rig`, in that order: the distances
// whose closures validation counts; an empty map when the rig lacks one of them.
DistanceMap closure_distances(const Rig& rig);

// What a validation reads: the val sequences and their windows, the masks' seed, the
// guidance's inputs (make_inpaint_inputs), the loss distances (L_marg), `closures`
// (closure_distances, or empty), and whether the error is squared (MSE) or absolute (L1).
struct InpaintValidationSet {
  const std::vector<Sequence>& sequences;
  const std::vector<Window>& windows;
  std::int64_t frames = 0;
  std::uint64_t seed = 0;
  InpaintGuide guide = InpaintGuide::none;
  const DistanceMap& loss_distances;
  const DistanceMap& controls;
  const DistanceMap& closures;
  bool squared = false;
};

// The fills of `fill_of` (given the batch's generator inputs, the whole window filled, [B, T, N]);
// the generator's (left in training mode after); and linear interpolation's (the straight
// line through each erased run, masked_linear_base).
using FillMethod = std::function<Var(const InpaintInputs&)>;
InpaintValidation validate_fills(const InpaintValidationSet& set, const FillMethod& fill_of);
InpaintValidation validate_fills(InpaintGenerator& generator, const InpaintValidationSet& set);
InpaintValidation validate_linear_fills(const InpaintValidationSet& set);

}  // namespace mograd
