#pragma once
// LSTMCell: one LSTM step, for loops that feed their own output back (the ch. 4 cleaner),
// where a whole-sequence call is impossible. For a sequence known in advance use LSTM
// (layers/lstm.h): it hoists the input projection of all steps into one GEMM.
//
// Exactly PyTorch's cell, gates stacked in the order i, f, g, o along the 4H axis:
//   a  = x·W_ih + b_ih + h·W_hh + b_hh            x [B, in], h, c [B, H], a [B, 4H]
//   i, f, o = σ(a_i), σ(a_f), σ(a_o)    g = tanh(a_g)
//   c' = f⊙c + i⊙g                      h' = o⊙tanh(c')
// Parameters as every cell's (layers/recurrent_cell.h), G = 4.
//
// Two implementations, chosen by RecurrentImpl:
//   composite  autograd ops (matmul, slice, sigmoid, tanh, mul, add): the reference,
//              differentiable to any order
//   fused      one node per step (layers/lstm_kernels.h): both GEMMs, the gate math in one
//              pass, a hand-written backward; first order only (a second-order gradient
//              through it raises the engine's error naming "lstm_cell_fused")
#include <span>
#include <string>

#include "layers/recurrent_stack.h"

namespace mograd {

// The recurrent state; either part may be undefined, meaning zeros.
struct LSTMState {
  Var h, c;  // [B, H] each
};

// One step as a function of its weights (so that gradient checks can make them inputs).
LSTMState lstm_cell(const Var& x, const LSTMState& state, const RecurrentWeights& w, RecurrentImpl impl = RecurrentImpl::fused);

// The composite gate math: pre-activations a [B, 4H] and c [B, H] (undefined: zeros) ->
// the new state. Shared by the composite cell and the composite sequence layer.
LSTMState lstm_gates_composite(const Var& a, const Var& c);

class LSTMCell : public RecurrentCell {
 public:
  LSTMCell(std::int64_t in, std::int64_t hidden, Generator& gen, RecurrentCellOptions options = {});

  // x [B, in], state (h, c) [B, H] each (default: zeros) -> the new state.
  LSTMState forward(const Var& x, const LSTMState& state = {});
  LSTMState operator()(const Var& x, const LSTMState& state = {}) { return forward(x, state); }

  // --- what the recurrent stack reads (layers/recurrent_stack.h) -------------------------
  using State = LSTMState;
  static constexpr const char* layer_name = "LSTM";
  static void check_state(const char* who, const LSTMState& state, std::int64_t batch, std::int64_t hidden, Dtype dtype,
                          const std::string& which = "");
  static const Var& hidden_of(const LSTMState& s) { return s.h; }
  // x·W_ih + (b_ih + b_hh): both biases, since nothing between them depends on the step.
  static Var project(const Var& x, const RecurrentWeights& w);
  // The composite step (the fused path runs whole layers, see layer()).
  static LSTMState step(const Var& projected, const LSTMState& state, const RecurrentWeights& w, RecurrentImpl impl);
  // Fused: one node over all steps and both directions (lstm_fused); composite: the stack's
  // composite loop. Defined in lstm.cpp.
  static RecurrentResult<LSTMState> layer(const Var& x, std::span<const RecurrentWeights> w,
                                          std::span<const LSTMState> initial, RecurrentImpl impl, bool want_final);
};

}  // namespace mograd
