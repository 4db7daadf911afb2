#pragma once
// Evaluation of ch. 5's editing models on held-out takes, their own controls in
// (c_e = c_gt, ch. 5.3.1): Table 5.1's MSE per face group, Fig. 5.10's mouth and right-eyelid
// closure TPR / FPR against the detection threshold, the robustness test
// (train/eval/plausibility.h), and Fig. 5.8's inner-lip distance curves of the first takes —
// per method: regressor only, ours (the full system), holden.
//
// MSE: over every frame and channel of the group, the whole takes run at once (not in
// windows). Closures: train/eval/closure.h on the rig's lip_gap_mid and eyelid_gap_right,
// pooled over the takes. Note its FPR is over the open frames of the truth; the thesis
// divides false positives by the actual closures instead.
#include <map>
#include <string>
#include <vector>

#include "train/eval/closure.h"
#include "train/eval/plausibility.h"
#include "train/models/editing_system.h"

namespace mograd {

inline constexpr const char* kMouthClosureDistance = kLipGapDistance;
inline constexpr const char* kEyelidClosureDistance = kEyelidGapDistances[0];  // the right eye, as Fig. 5.10
inline constexpr double kClosureLengthThresholdCm = 0.025;  // the Holden claim's threshold

// Thresholds of Fig. 5.10: 0.025 to 0.6 cm in steps of 0.025 (so kLipContactCm and
// kEyelidClosedCm are among them).
std::vector<double> closure_thresholds();
// The index of the threshold nearest `cm`.
std::size_t nearest_threshold(const std::vector<double>& thresholds, double cm);

struct EditingScore {
  std::vector<double> sse;            // per group of the layout
  std::vector<std::int64_t> values;   // elements per group
  std::vector<ClosureCounts> mouth, eyelid;  // per threshold
  // Mouth closures at kClosureLengthThresholdCm by the closure's length (closure.h).
  std::vector<ClosureCounts> mouth_by_length;
  std::map<std::string, Plausibility> robustness;  // per scenario
  double mse(std::size_t group) const;
};

// Fig. 5.8: the inner-lip distance (kMouthClosureDistance, cm) of one take at every frame,
// of the truth and of each method's animation from the take's own controls.
struct LipCurve {
  std::string take;
  std::vector<double> truth;
  std::map<EditingMethod, std::vector<double>> methods;
};
inline constexpr std::size_t kLipCurveTakes = 3;  // Fig. 5.8 shows a few sequences

struct EditingReport {
  EditingLayout layout;   // the groups the MSE columns follow
  std::vector<double> thresholds;
  std::vector<std::string> subjects;
  std::int64_t takes = 0, frames = 0;
  std::map<EditingMethod, EditingScore> methods;
  // The trivial editor beside them: every frame the mean pose of the takes scored (the best
  // constant pose, measured on the held-out takes themselves), MSE and closures only.
  EditingScore mean_pose;
  std::vector<LipCurve> lip_curves;  // the first kLipCurveTakes takes (over folds: the first folds')
  void add(const EditingReport& other);  // pooled over folds (same layout and thresholds)
};

// One take's share of a EditingScore: the squared error of `predicted` against `truth`
// ([T, C] float32) per group of `layout`, and the closures at `thresholds`; and the pooling.
EditingScore score_editing_take(const EditingLayout& layout, const Tensor& truth, const Tensor& predicted,
                               const std::vector<double>& thresholds);
void add_method_score(EditingScore& into, const EditingScore& from);

// Runs every method of `systems` (ours gives regressor and ours, a Holden model holden) on
// `takes`, and scores the mean pose beside them. The systems must share the channel layout.
EditingReport evaluate_editing(const std::vector<EditingSystem*>& systems, const std::vector<Sequence>& takes,
                               std::uint64_t seed = 1);

// Fig. 5.10: TPR and FPR of mouth and eyelid closures against the threshold, one series per method.
std::string closure_figure_svg(const EditingReport& report);
// Fig. 5.8: a panel per take of report.lip_curves, the truth and every method over the frames.
std::string lip_curves_figure_svg(const EditingReport& report);

}  // namespace mograd
