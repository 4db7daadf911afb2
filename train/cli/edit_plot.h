#pragma once
// `mograd edit --plot`: what an edit did, in frames, with the edited frames marked — each
// control it changed (the input's curve, the target, and the output's measured back on the
// rig) and the blendshape channels it moved most (before and after).
#include <string>

#include "tensor/tensor.h"
#include "train/models/editing_layout.h"

namespace mograd {

struct EditPlot {
  std::string title;
  const Tensor* before = nullptr;   // the take's weights [T, C]
  const Tensor* after = nullptr;    // the edited take's [T, C]
  const Tensor* targets = nullptr;  // the edited control curves [T, D]
};

// Writes the SVG atomically; `layout` measures the controls of before and after, and the
// edited frames are those whose measured controls the targets change.
void plot_edit(const std::string& path, const EditingLayout& layout, const EditPlot& plot);

}  // namespace mograd
