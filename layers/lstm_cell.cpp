#include "layers/lstm_cell.h"

#include "autograd/ops.h"
#include "layers/lstm_kernels.h"

namespace mograd {

LSTMState lstm_gates_composite(const Var& a, const Var& c) {
  const std::int64_t H = a.size(1) / 4;
  std::vector<Var> gates = split(a, 1, {H, H, H, H});
  Var i = sigmoid(gates[0]), f = sigmoid(gates[1]), g = tanh(gates[2]), o = sigmoid(gates[3]);
  Var c_new = c.defined() ? f * c + i * g : i * g;
  return {o * tanh(c_new), c_new};
}

LSTMState lstm_cell(const Var& x, const LSTMState& state, const RecurrentWeights& w, RecurrentImpl impl) {
  if (impl == RecurrentImpl::fused) {
    Var packed = lstm_cell_fused(x, state.h, state.c, w.w_ih, w.w_hh, w.b_ih, w.b_hh);
    const std::int64_t H = w.w_hh.size(0);
    return {slice(packed, 1, 0, H), slice(packed, 1, H, 2 * H)};
  }
  Var a = matmul(x, w.w_ih) + w.b_ih;
  if (state.h.defined()) a = a + matmul(state.h, w.w_hh);
  return lstm_gates_composite(a + w.b_hh, state.c);
}

LSTMCell::LSTMCell(std::int64_t in, std::int64_t hidden, Generator& gen, RecurrentCellOptions options)
    : RecurrentCell("LSTMCell", 4, in, hidden, gen, options) {}

void LSTMCell::check_state(const char* who, const LSTMState& state, std::int64_t batch, std::int64_t hidden, Dtype dtype,
                           const std::string& which) {
  check_state_part(who, state.h, "h", batch, hidden, dtype, which);
  check_state_part(who, state.c, "c", batch, hidden, dtype, which);
}

LSTMState LSTMCell::forward(const Var& x, const LSTMState& state) {
  check_input(x);
  check_state("LSTMCell", state, x.size(0), hidden_size(), x.dtype());
  return lstm_cell(x, state, weights(), impl());
}

Var LSTMCell::project(const Var& x, const RecurrentWeights& w) { return matmul(x, w.w_ih) + (w.b_ih + w.b_hh); }

LSTMState LSTMCell::step(const Var& projected, const LSTMState& state, const RecurrentWeights& w, RecurrentImpl) {
  Var a = projected;
  if (state.h.defined()) a = a + matmul(state.h, w.w_hh);
  return lstm_gates_composite(a, state.c);
}

}  // namespace mograd
