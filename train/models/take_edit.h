#pragma once
// Writing an edit of a take's control curves back into the take, as `mograd edit` and the
// browser editor (`mograd serve`) both do: the chapter 5 system rebuilds the weights from
// the edited controls; on the frames the edit changed they are fitted to those controls
// through the rig (control_fit.h) and blended into the take's own frames over
// kEditBlendFrames either side; every other frame stays the take's.
#include <cstdint>
#include <vector>

#include "tensor/tensor.h"
#include "train/models/editing_system.h"

namespace mograd {

// How an edit is written back into the take.
struct EditOptions {
  // false (the default): the frames whose controls the edit changed take the model's
  // output, blended into the input's own frames over kEditBlendFrames either side, and
  // every other frame is the input's; true: the whole take is rebuilt from its controls.
  bool whole_take = false;
  // false: the weights are clipped to their range [0, 1] (what an animation tool takes).
  bool raw = false;
  // true: the frames the edit changed (every frame with whole_take) are fitted to their
  // controls (control_fit.h) after the model; false: the model's output as it is (the
  // thesis's system alone).
  bool fit_controls = true;
};
inline constexpr std::int64_t kEditBlendFrames = 8;

// The frames [T] on which `after` (edited control curves [T, D]) differs from `before`.
std::vector<bool> changed_frames(const Tensor& before, const Tensor& after);

// The take `weights` [T, C], whose control curves are `before` [T, D], edited to the
// control curves `targets` [T, D] → the edited weights [T, C].
Tensor apply_control_edit(EditingSystem& model, const Tensor& weights, const Tensor& before, const Tensor& targets,
                          EditingMethod method, const EditOptions& options = {});

}  // namespace mograd
