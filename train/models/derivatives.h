#pragma once
// Derivatives along time divided by the real time step (THESIS.md eq. 4.1), on time-major
// tracks: x [T, ...] with dt [T, ..., 1] (or any shape broadcasting against x's rows), dt[n]
// being the time from frame n to frame n+1.
#include "tensor/tensor.h"

namespace mograd {

// Forward: d[n] = (x[n+1] − x[n]) / dt[n], n = 0..T−2 → [T−1, ...].
Tensor forward_difference(const Tensor& x, const Tensor& dt);
// Causal (what is known at frame n): d[n] = (x[n] − x[n−1]) / dt[n−1], d[0] = 0 → [T, ...].
Tensor backward_difference(const Tensor& x, const Tensor& dt);

}  // namespace mograd
