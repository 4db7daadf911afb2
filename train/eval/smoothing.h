#pragma once
// The smoothing baselines of the thesis's Table 4.1, over [T, C] curves (each channel
// filtered independently along time):
//   exponential (causal):  x̂[n] = γ·x[n] + (1 − γ)·x̂[n−1],  x̂[0] = x[0]
//   Gaussian (offline):    x̂[n] = Σ_k w_k x[n+k] / Σ_k w_k,  w_k = exp(−k²/2σ²), |k| ≤ ⌈3σ⌉,
//                          the weights renormalised where the window runs off either end.
// σ is in frames, as the thesis gives it.
#include "tensor/tensor.h"

namespace mograd {

Tensor exponential_smoothing(const Tensor& x, double gamma);
Tensor gaussian_smoothing(const Tensor& x, double sigma_frames);
// Mean over all elements of (a − b)², accumulated in double.
double mean_squared_error(const Tensor& a, const Tensor& b);

}  // namespace mograd
