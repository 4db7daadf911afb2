#pragma once
// The fused LSTM: one node for a whole layer over a whole sequence (or one step), with a
// hand-written tensor backward. First order only: the composite path (layers/lstm.h,
// RecurrentImpl::composite) is the reference it is tested against and the route for gradients
// of gradients.
//
// Per direction, with the gate order of PyTorch (i, f, g, o stacked along the 4H axis):
//   a_t = x_t·W_ih + b_ih + h_{t−1}·W_hh + b_hh                      [B, 4H]
//   i, f, o = σ(a_i), σ(a_f), σ(a_o)     g = tanh(a_g)
//   c_t = f⊙c_{t−1} + i⊙g                h_t = o⊙tanh(c_t)
// and, going back in time with dh_t (from the output and from step t+1) and dc_t:
//   dc = dc_t + dh_t⊙o⊙(1 − tanh²c_t)     dc_{t−1} = dc⊙f
//   da_i = dc⊙g⊙i(1−i)   da_f = dc⊙c_{t−1}⊙f(1−f)   da_g = dc⊙i⊙(1−g²)   da_o = dh_t⊙tanh c_t⊙o(1−o)
//   dh_{t−1} += da_t·W_hhᵀ
//   dx = da·W_ihᵀ,  dW_ih = xᵀ·da,  dW_hh = h_prevᵀ·da,  db_ih = db_hh = Σ_rows da
//
// How it is fast:
// - The input projection of all T steps is ONE product ([B·T, in]·[in, 4H]); a step only
//   adds h_{t−1}·W_hh and runs the gate math in one pass over its rows (on SIMD packets).
// - Backward keeps da for every step in one buffer, so dx, dW_ih and dW_hh are one product
//   each over all steps; per step only da_t·W_hhᵀ remains, and Σ da (the bias gradient) is
//   summed while da_t is in cache.
// - The products are small register-tiled kernels of the .cpp: no packing, no zero-fill,
//   and the same bits however the work is split.
// - Everything is batch-major, as the public API ([B, T, C]): step t's rows are read and
//   written with the stride of the [B, T, ·] buffers, nothing is copied to or from time-major.
// - With two threads the time loop runs in one parallel region: each thread owns a range
//   of hidden units (or, bidirectional, a direction) — its gate columns, its cells, its
//   outputs — and the threads meet at one barrier per step. No float is reduced across
//   threads, so 1 and 2 threads give the same bits (tested).
// - The reverse direction walks time backwards inside the kernel: no reversed copies.
//
// Saved for backward (LstmSaved): the activated gates, c_t, tanh(c_t) and the h_{t−1} each
// step read; the inputs come from the node itself. Nothing else.
#include <array>
#include <span>
#include <vector>

#include "autograd/var.h"
#include "tensor/tensor.h"

namespace mograd {

// The six parts of one direction, in the order its node takes them as inputs (after x):
// the parameters w_ih [in, 4H], w_hh [H, 4H], b_ih, b_hh [4H], and the initial state h0, c0
// [B, H] (undefined: zeros). One struct of any part type: the tensors, their gradients, the
// Vars of a node, whether each gradient is wanted.
template <class P> struct LstmParts {
  P w_ih, w_hh, b_ih, b_hh, h0, c0;
  static constexpr std::size_t count = 6;
  // Part j in input order (0 w_ih ... 5 c0).
  P& operator[](std::size_t j) { return *std::array<P*, count>{&w_ih, &w_hh, &b_ih, &b_hh, &h0, &c0}[j]; }
  const P& operator[](std::size_t j) const { return const_cast<LstmParts&>(*this)[j]; }
};
// Where part j of direction d sits among a fused node's inputs (x is input 0).
constexpr std::size_t lstm_input(std::size_t direction, std::size_t part) {
  return 1 + LstmParts<bool>::count * direction + part;
}

// One direction's parameters and initial state, as tensors.
struct LstmDirection : LstmParts<Tensor> {
  bool reverse = false;  // walk time from T−1 down to 0
};

// What backward reads, saved by the forward pass. Direction d's block of a row is
// channels [d·C, (d+1)·C) of [B, T, D·C].
struct LstmSaved {
  Tensor gates;       // [B, T, D·4H] activated gates i, f, g, o
  Tensor cells;       // [B, T, D·H]  c_t
  Tensor tanh_cells;  // [B, T, D·H]  tanh(c_t)
  Tensor hprev;       // [B, T, D·H]  the h that step t multiplied by W_hh (h0 at the first step)
};

// x [B, T, in] -> [B, T + final_cell, D·H]: h_t for every step, directions concatenated on
// the channel axis (the reverse direction's h_t stays at time t). With final_cell, slot T
// holds each direction's last cell state (c_T, or c_0 of the reverse direction).
Tensor lstm_sequence_forward(const Tensor& x, std::span<const LstmDirection> dirs, bool final_cell, LstmSaved& saved);

// Gradients of lstm_sequence_forward given dy (its output's shape): returns dx when
// want_x (else undefined) and fills grads[d] with the parts wanted[d] asks for; the rest
// stay undefined.
// When `pre_activation_grads` is not null it receives da [B, T, D·4H], the factor the
// weight gradients are made of (dW_ih = xᵀ·da, dW_hh = h_prevᵀ·da), for a caller that forms
// them itself.
Tensor lstm_sequence_backward(const Tensor& dy, const Tensor& x, std::span<const LstmDirection> dirs, bool final_cell,
                              const LstmSaved& saved, bool want_x, std::span<LstmParts<Tensor>> grads,
                              std::span<const LstmParts<bool>> wanted, Tensor* pre_activation_grads = nullptr);

// --- the fused ops on Vars (one recorded node each) ---------------------------------------

// One layer, one or two directions, over x [B, T, in]. w_ih[d] ... c0[d] per direction
// (h0, c0 may be undefined: zeros). Returns [B, T + final_cell, D·H] (see above). The
// node is "lstm_fused"; its inputs are x, then each direction's parts (lstm_input).
struct LstmDirectionVars : LstmParts<Var> {
  bool reverse = false;
};
Var lstm_fused(const Var& x, std::span<const LstmDirectionVars> dirs, bool final_cell);

// One step: x [B, in], state (h, c) [B, H] each (undefined: zeros) -> [B, 2H] = [h' | c'].
// A node has one output, so the new state comes packed; callers slice h' and c' from it
// (layers/lstm_cell.h does). The node is "lstm_cell_fused"; its inputs are x, w_ih, w_hh,
// b_ih, b_hh, h, c. It runs the sequence kernel with T = 1.
Var lstm_cell_fused(const Var& x, const Var& h, const Var& c, const Var& w_ih, const Var& w_hh, const Var& b_ih,
                    const Var& b_hh);

// --- one row, no graph ---------------------------------------------------------------------

// The gate math of one step for one row, on raw buffers (inference engines that make the
// products themselves, e.g. the streamed cleaner): a [4H] pre-activations without bias,
// bias [4H] (b_ih + b_hh), c [H] the cell, updated in place; tanh_c [H] receives tanh(c')
// and h [H] h'. `a` is overwritten with the activated gates. The same packet code as the
// kernels above.
void lstm_gate_step(float* a, const float* bias, float* c, float* tanh_c, float* h, std::int64_t H);

}  // namespace mograd
