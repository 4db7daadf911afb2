#pragma once
// LSTMCell: one LSTM step, for loops that feed their own output back (the ch. 4 cleaner),
// where a whole-sequence call is impossible. For a sequence known in advance use LSTM
// (layers/lstm.h): it hoists the input projection of all steps into one GEMM.
//
// Exactly PyTorch's cell, gates stacked in the order i, f, g, o along the 4H axis:
//   a  = x·W_ih + b_ih + h·W_hh + b_hh            x [B, in], h, c [B, H], a [B, 4H]
//   i, f, o = σ(a_i), σ(a_f), σ(a_o)    g = tanh(a_g)
//   c' = f⊙c + i⊙g                      h' = o⊙tanh(c')
// Weights are stored [in, 4H] and [H, 4H] (like Linear, [in, out]: PyTorch stores the
// transposes), initialised U(−1/√H, 1/√H) like PyTorch; names w_ih, w_hh, b_ih, b_hh.
//
// Two implementations, chosen by LSTMImpl:
//   composite  autograd ops (matmul, slice, sigmoid, tanh, mul, add): the reference,
//              differentiable to any order
//   fused      one node per step (layers/lstm_kernels.h): both GEMMs, the gate math in one
//              pass, a hand-written backward; first order only (a second-order gradient
//              through it raises the engine's error naming "lstm_cell_fused")
#include <string>

#include "layers/module.h"
#include "tensor/random.h"

namespace mograd {

enum class LSTMImpl { fused, composite };

// The recurrent state; either part may be undefined, meaning zeros.
struct LSTMState {
  Var h, c;  // [B, H] each
};

// One direction of one layer.
struct LSTMWeights {
  Var w_ih, w_hh, b_ih, b_hh;  // [in, 4H], [H, 4H], [4H], [4H]
};

// One step as a function of its weights (so that gradient checks can make them inputs).
LSTMState lstm_cell(const Var& x, const LSTMState& state, const LSTMWeights& w, LSTMImpl impl = LSTMImpl::fused);

// The composite gate math: pre-activations a [B, 4H] and c [B, H] (undefined: zeros) ->
// the new state. Shared by the composite cell and the composite sequence layer.
LSTMState lstm_gates_composite(const Var& a, const Var& c);

struct LSTMCellOptions {
  LSTMImpl impl = LSTMImpl::fused;
  Dtype dtype = Dtype::f32;
};

class LSTMCell : public Module {
 public:
  LSTMCell(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMCellOptions options = {});

  // x [B, in], state (h, c) [B, H] each (default: zeros) -> the new state.
  LSTMState forward(const Var& x, const LSTMState& state = {});
  LSTMState operator()(const Var& x, const LSTMState& state = {}) { return forward(x, state); }
  std::string describe() const override;

  std::int64_t input_size() const { return in_; }
  std::int64_t hidden_size() const { return hidden_; }
  LSTMImpl impl() const { return impl_; }
  void set_impl(LSTMImpl impl) { impl_ = impl; }
  LSTMWeights weights() const { return {*w_ih_, *w_hh_, *b_ih_, *b_hh_}; }
  Var& w_ih() { return *w_ih_; }
  Var& w_hh() { return *w_hh_; }
  Var& b_ih() { return *b_ih_; }
  Var& b_hh() { return *b_hh_; }

  // "[who] ..." errors for an input of the wrong shape (shared with LSTM).
  static void check_state(const char* who, const LSTMState& state, std::int64_t batch, std::int64_t hidden, Dtype dtype,
                          const std::string& which = "");

 private:
  std::int64_t in_, hidden_;
  LSTMImpl impl_;
  Var *w_ih_, *w_hh_, *b_ih_, *b_hh_;
};

}  // namespace mograd
