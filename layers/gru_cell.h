#pragma once
// GRUCell: one GRU step (for loops that feed their own output back); for a sequence known
// in advance use GRU (layers/gru.h), which hoists the input projection of all steps into
// one GEMM.
//
// Exactly PyTorch's cell (torch.nn.GRU), gates stacked in the order r, z, n along the 3H
// axis:
//   gi = x·W_ih + b_ih     gh = h·W_hh + b_hh                      x [B, in], h [B, H]
//   r = σ(gi_r + gh_r)     z = σ(gi_z + gh_z)
//   n = tanh(gi_n + r⊙gh_n)      (b_hn stays inside r⊙: it cannot be folded into b_ih)
//   h' = (1 − z)⊙n + z⊙h
// Parameters as every cell's (layers/recurrent_cell.h), G = 3.
//
// Two implementations, chosen by RecurrentImpl:
//   composite  autograd ops: the reference, differentiable to any order
//   fused      gi by autograd matmul, the rest one node (layers/gru_kernels.h, "gru_fused":
//              the sequence kernel with T = 1) with a hand-written backward; first order only
#include <span>
#include <string>

#include "layers/recurrent_stack.h"

namespace mograd {

// The recurrent state; h undefined means zeros.
struct GRUState {
  Var h;  // [B, H]
};

// One step as a function of its weights (so that gradient checks can make them inputs).
GRUState gru_cell(const Var& x, const GRUState& state, const RecurrentWeights& w, RecurrentImpl impl = RecurrentImpl::fused);

class GRUCell : public RecurrentCell {
 public:
  GRUCell(std::int64_t in, std::int64_t hidden, Generator& gen, RecurrentCellOptions options = {});

  // x [B, in], state h [B, H] (default: zeros) -> the new state.
  GRUState forward(const Var& x, const GRUState& state = {});
  GRUState operator()(const Var& x, const GRUState& state = {}) { return forward(x, state); }

  // --- what the recurrent stack reads (layers/recurrent_stack.h) -------------------------
  using State = GRUState;
  static constexpr const char* layer_name = "GRU";
  static void check_state(const char* who, const GRUState& state, std::int64_t batch, std::int64_t hidden, Dtype dtype,
                          const std::string& which = "");
  static const Var& hidden_of(const GRUState& s) { return s.h; }
  // gi = x·W_ih + b_ih for every step (b_hh cannot join it: b_hn is multiplied by r).
  static Var project(const Var& x, const RecurrentWeights& w);
  // One step from gi [B, 3H]: the fused node or the composite gates (the composite loop's
  // step, and the cell's).
  static GRUState step(const Var& gi, const GRUState& state, const RecurrentWeights& w, RecurrentImpl impl);
  // Composite: the stack's loop over step(). Fused: per direction, the projection and one
  // gru_fused node over all steps.
  static RecurrentResult<GRUState> layer(const Var& x, std::span<const RecurrentWeights> w,
                                         std::span<const GRUState> initial, RecurrentImpl impl, bool want_final);
};

}  // namespace mograd
