#pragma once
// The fused GRU: one node for one direction of a layer over a whole sequence (the one-step
// cell is the sequence with T = 1), with a hand-written tensor backward; first order only.
// The composite step (layers/gru_cell.h, RecurrentImpl::composite) is the reference it is
// tested against and the route for gradients of gradients.
//
// With gi = x·W_ih + b_ih computed outside for every step at once (one matmul), gates r, z,
// n in PyTorch's order along the 3H axis, per step:
//   gh = h·W_hh + b_hh                                               [B, 3H]
//   r = σ(gi_r + gh_r)   z = σ(gi_z + gh_z)   n = tanh(gi_n + r⊙gh_n)
//   h' = (1 − z)⊙n + z⊙h
// and back in time, from dh' (the output's gradient plus what step t+1 sends back):
//   dz = dh'⊙(h − n)   dn = dh'⊙(1 − z)   da_n = dn⊙(1 − n²)   dr = da_n⊙gh_n
//   da_r = dr⊙r(1−r)   da_z = dz⊙z(1−z)
//   dgi = [da_r, da_z, da_n]          dgh = [da_r, da_z, da_n⊙r]
//   dh = dh'⊙z + dgh·W_hhᵀ            dW_hh = Σ_t h_tᵀ·dgh_t    db_hh = Σ dgh
// Why one node per sequence: a graph of per-step nodes (the composite path) slices step t
// out of gi, and each slice's backward pads its gradient back to the whole [B, T, 3H] — T
// full-size tensors summed. Here dgi is written step by step into one buffer, and dW_hh is
// one product over all steps' rows (left to the engine as factors, GradContext::defer_outer,
// when W_hh is a leaf: a cell looped by its caller then multiplies them once, not per step).
// The steps run time-major inside (one transposed copy of gi in, of h out), so every step
// reads and writes contiguous rows.
#include "autograd/var.h"

namespace mograd {

// gi [B, T, 3H], h0 [B, H] (undefined: zeros), w_hh [H, 3H], b_hh [3H] -> h_t for every t
// [B, T, H]; `reverse` runs t from T−1 down to 0 (h_t stays at time t). The node is
// "gru_fused"; its inputs are gi, h0, w_hh, b_hh.
Var gru_fused(const Var& gi, const Var& h0, const Var& w_hh, const Var& b_hh, bool reverse);

// --- one row, no graph ---------------------------------------------------------------------

// The gate math of one step for one row, on raw buffers (inference engines that make the
// products themselves, e.g. the streamed cleaner): gi [3H] = x·W_ih + b_ih, gh [3H] = h·W_hh
// without its bias, b_hh [3H], h [H] the state -> h_new [H] (not aliasing h). The same packet
// code as the kernel above.
void gru_gate_step(const float* gi, const float* gh, const float* b_hh, const float* h, float* h_new, std::int64_t H);

}  // namespace mograd
