#pragma once
// Holding an edit to its controls. The chapter 5 system maps control curves to weights, but
// what it outputs, measured back through the rig, only approaches the controls it was given
// (the autoencoder pulls an edit back toward the poses it was trained on). On the frames an
// edit changed, fit_controls moves each frame's weights to the nearest ones (in the least
// squares sense) whose control distances are the requested ones: Gauss-Newton on
//
//   Σ_k (d_k(w) − target_k)² + kControlFitDamping · |w − w_model|²,   w in [0, 1],
//
// over the rig's own distance map (exact, correctives and Euclidean distances included),
// linearised afresh at each of kControlFitSteps steps. The damping keeps every weight the
// controls do not decide at the model's value. The controls an edit changed weigh
// kEditedControlWeight times the others: when the rig cannot meet all of them (wider
// corners with the mouth's width kept), the edit is what the user asked for.
#include <cstdint>
#include <vector>

#include "tensor/tensor.h"
#include "train/models/editing_layout.h"

namespace mograd {

inline constexpr int kControlFitSteps = 8;
inline constexpr double kControlFitDamping = 1e-3;  // cm² per unit weight²
inline constexpr double kEditedControlWeight = 100.0;

// `weights` [T, C] float32 (the model's output) on the frames `frames[t]` (true: fit) moved
// so that the control distances of every group of `layout` measure `targets` [T, D] there
// (a control whose target differs from `before` [T, D], the input's, is an edited one);
// every other frame is returned as it was.
Tensor fit_controls(const EditingLayout& layout, const Tensor& weights, const Tensor& before, const Tensor& targets,
                    const std::vector<bool>& frames);

}  // namespace mograd
