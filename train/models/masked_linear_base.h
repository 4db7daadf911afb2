#pragma once
// The straight line through each erased run, from the kept frames either side: what the
// generator adds its output to when it fills over linear interpolation (InpaintFill::over_linear).
// A generator that outputs nothing then fills as linear interpolation does, so what it learns
// is the motion linear interpolation lacks rather than the whole pose, and its fills start at
// the baseline instead of below it.
#include "tensor/tensor.h"

namespace mograd {

// masked X_i [B, T, N] (the kept frames' values), mask M [B, T, 1] (1 = erased) -> [B, T, N]:
// kept frames unchanged; an erased run between two kept frames the line between them; a run
// at a window's edge the one kept frame beside it, held; a window erased whole, zeros (the
// neutral face). Float32 or float64, as `masked`.
Tensor masked_linear_base(const Tensor& masked, const Tensor& mask);

}  // namespace mograd
