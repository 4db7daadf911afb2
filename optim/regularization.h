#pragma once
// Weight penalties and gradient clipping.
#include <functional>
#include <string>
#include <vector>

#include "optim/optimizer.h"

namespace mograd {

// --- L2 penalty --------------------------------------------------------------------------
// l2_penalty(ps) = Σ_p Σ_i p_i², a differentiable rank-0 Var (gradient 2·p), summed in the
// order given. It covers exactly the parameters passed: biases and BatchNorm's scale and
// shift are included if they are in the list. The ch. 5 loss "MSE + β·L2(weights)"
// penalises weights only (as Keras' kernel_regularizer=l2(β), which is also Σ w², no ½):
// pass the `weights_only` filter for that. Frozen parameters passed in add a constant.
// An empty list gives a float32 zero. All parameters must share one dtype.
//
// Equivalent without a graph: Adam/SGD with weight_decay = 2β over the same parameters
// apply the same gradient (the reported loss then leaves the penalty out).
Var l2_penalty(const std::vector<Var>& parameters);

using ParameterFilter = std::function<bool(const std::string& name, const Var& parameter)>;
// Over the named parameters that `keep` accepts (all of them when `keep` is empty).
Var l2_penalty(const NamedParameters& parameters, const ParameterFilter& keep = {});

// Weight matrices and kernels — the parameters of rank 2 and more (Linear [in, out], Conv1D
// [K, Cin, Cout], LSTM weights) — not biases, BatchNorm scale/shift or other vectors.
bool weights_only(const std::string& name, const Var& parameter);
// The named parameters that `keep` accepts, in order.
NamedParameters filter_parameters(const NamedParameters& parameters, const ParameterFilter& keep);

// --- gradient-norm clipping ----------------------------------------------------------------
// PyTorch's clip_grad_norm_ with the 2-norm: total = ‖(all gradients concatenated)‖₂ over
// the parameters with a defined gradient (others are skipped); when
// coef = max_norm / (total + 1e-6) is below 1 (so, when total > max_norm up to the 1e-6),
// every gradient is multiplied by coef. Returns total, the norm before clipping. A
// parameter listed twice counts once.
//
// The total is accumulated in float64, in fixed-size chunks summed in a fixed order (the
// parameters' order, then the chunks'), so it has the same bits at any thread count. A
// clipped gradient is replaced by a new tensor (the parameter's .grad() then holds it):
// gradients of different parameters may share storage after backward(), so scaling in
// place could scale one buffer twice. With error_if_nonfinite a NaN/inf total throws;
// without it (PyTorch's default) the scaling goes ahead as PyTorch's does.
double clip_grad_norm(const std::vector<Var>& parameters, double max_norm, bool error_if_nonfinite = false);
double clip_grad_norm(const NamedParameters& parameters, double max_norm, bool error_if_nonfinite = false);
// The same total norm, without clipping (for logging).
double grad_norm(const std::vector<Var>& parameters);

}  // namespace mograd
