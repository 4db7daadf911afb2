#include "layers/lstm_cell.h"

#include <cmath>
#include <fmt/format.h>

#include "autograd/ops.h"
#include "layers/init.h"
#include "layers/lstm_kernels.h"

namespace mograd {

LSTMState lstm_gates_composite(const Var& a, const Var& c) {
  const std::int64_t H = a.size(1) / 4;
  std::vector<Var> gates = split(a, 1, {H, H, H, H});
  Var i = sigmoid(gates[0]), f = sigmoid(gates[1]), g = tanh(gates[2]), o = sigmoid(gates[3]);
  Var c_new = c.defined() ? f * c + i * g : i * g;
  return {o * tanh(c_new), c_new};
}

LSTMState lstm_cell(const Var& x, const LSTMState& state, const LSTMWeights& w, LSTMImpl impl) {
  if (impl == LSTMImpl::fused) {
    Var packed = lstm_cell_fused(x, state.h, state.c, w.w_ih, w.w_hh, w.b_ih, w.b_hh);
    const std::int64_t H = w.w_hh.size(0);
    return {slice(packed, 1, 0, H), slice(packed, 1, H, 2 * H)};
  }
  Var a = matmul(x, w.w_ih) + w.b_ih;
  if (state.h.defined()) a = a + matmul(state.h, w.w_hh);
  return lstm_gates_composite(a + w.b_hh, state.c);
}

LSTMCell::LSTMCell(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMCellOptions options)
    : in_(in), hidden_(hidden), impl_(options.impl) {
  if (in < 1 || hidden < 1) fail("[LSTMCell] sizes must be positive, got {} -> {}", in, hidden);
  const double bound = 1.0 / std::sqrt(static_cast<double>(hidden));
  w_ih_ = &register_parameter("w_ih", uniform_init({in, 4 * hidden}, bound, gen, options.dtype));
  w_hh_ = &register_parameter("w_hh", uniform_init({hidden, 4 * hidden}, bound, gen, options.dtype));
  b_ih_ = &register_parameter("b_ih", uniform_init({4 * hidden}, bound, gen, options.dtype));
  b_hh_ = &register_parameter("b_hh", uniform_init({4 * hidden}, bound, gen, options.dtype));
}

void LSTMCell::check_state(const char* who, const LSTMState& state, std::int64_t batch, std::int64_t hidden, Dtype dtype,
                           const std::string& which) {
  for (auto [v, name] : {std::pair{&state.h, "h"}, std::pair{&state.c, "c"}}) {
    if (!v->defined()) continue;
    if (!(v->shape() == Shape{batch, hidden}))
      fail("[{}] expected {}state {} [{}, {}] (batch, hidden), got {}", who, which, name, batch, hidden, v->shape().str());
    if (v->dtype() != dtype)
      fail("[{}] {}state {} is {}, the input is {}", who, which, name, dtype_name(v->dtype()), dtype_name(dtype));
  }
}

LSTMState LSTMCell::forward(const Var& x, const LSTMState& state) {
  if (x.rank() != 2 || x.size(1) != in_) fail("[LSTMCell] expected input [B, {}], got {}", in_, x.shape().str());
  if (x.dtype() != w_ih_->dtype())
    fail("[LSTMCell] input is {}, the weights are {}", dtype_name(x.dtype()), dtype_name(w_ih_->dtype()));
  check_state("LSTMCell", state, x.size(0), hidden_, x.dtype());
  return lstm_cell(x, state, weights(), impl_);
}

std::string LSTMCell::describe() const {
  return fmt::format("LSTMCell({} -> {}{})", in_, hidden_, impl_ == LSTMImpl::composite ? ", composite" : "");
}

}  // namespace mograd
