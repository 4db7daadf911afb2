#pragma once
// The fused GRU step: one node with a hand-written tensor backward, first order only. The
// composite step (layers/gru_cell.h, RecurrentImpl::composite) is the reference it is
// tested against and the route for gradients of gradients.
//
// With gi = x·W_ih + b_ih computed outside (so that a sequence hoists it out of the time
// loop: one matmul for all steps), gates r, z, n in PyTorch's order along the 3H axis:
//   gh = h·W_hh + b_hh                                               [B, 3H]
//   r = σ(gi_r + gh_r)   z = σ(gi_z + gh_z)   n = tanh(gi_n + r⊙gh_n)
//   h' = (1 − z)⊙n + z⊙h
// and back, from dh':
//   dz = dh'⊙(h − n)   dn = dh'⊙(1 − z)   da_n = dn⊙(1 − n²)   dr = da_n⊙gh_n
//   da_r = dr⊙r(1−r)   da_z = dz⊙z(1−z)
//   dgi = [da_r, da_z, da_n]          dgh = [da_r, da_z, da_n⊙r]
//   dh = dh'⊙z + dgh·W_hhᵀ            dW_hh = hᵀ·dgh    db_hh = Σ_rows dgh
// What makes it cheaper than the composite step: one product (h·W_hh) and one pass over
// the rows for the gate math forward, one pass and one product (dgh·W_hhᵀ) backward,
// where the composite graph has a dozen nodes and their temporaries. W_hh's gradient is
// left to the engine as factors (GradContext::defer_outer) where it can, so a loop over T
// steps multiplies them once, not once per step.
#include "autograd/var.h"

namespace mograd {

// gi [B, 3H], h [B, H] (undefined: zeros), w_hh [H, 3H], b_hh [3H] -> h' [B, H]. The node is
// "gru_cell_fused"; its inputs are gi, h, w_hh, b_hh.
Var gru_cell_fused(const Var& gi, const Var& h, const Var& w_hh, const Var& b_hh);

}  // namespace mograd
