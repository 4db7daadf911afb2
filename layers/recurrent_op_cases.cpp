// Gradient checks of the recurrent layers. Weights and initial states are the checked
// function's inputs (so gradients wrt the input, the states AND the weights are compared
// with finite differences). Sizes are tiny (B = 2, T = 5, in = 3, H = 4): a gradcheck costs
// one backward per output element and two forwards per input element.
//   lstm_cell        composite cell, orders 1 and 2
//   lstm_cell_fused  the fused step, order 1
//   lstm             2 layers, residual (layer 1 only: layer 0 has in ≠ H), dropout between
//                    them (a fixed seed, so every evaluation draws the same mask), initial
//                    and final states; composite, orders 1 and 2
//   lstm_fused       the same stack through the fused layer op, order 1
//   bilstm           2 bidirectional layers, residual (layer 1: 2H in, 2H out), composite, order 1
//   bilstm_fused     the same through the fused layer op, order 1
#include "autograd/ops.h"
#include "layers/lstm.h"
#include "layers/op_cases.h"
#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

using namespace op_case;
constexpr std::int64_t B = 2, T = 5, In = 3, H = 4;


// Weights of moderate size keep the gates away from saturation, where every derivative
// is tiny and the check says little.
Tensor weight(Generator& g, const Shape& s) { return rand_uniform(s, -0.8, 0.8, g, f64); }

void add_weights(Inputs& in, Generator& g, std::int64_t layer_in) {
  in.push_back(weight(g, {layer_in, 4 * H}));
  in.push_back(weight(g, {H, 4 * H}));
  in.push_back(weight(g, {4 * H}));
  in.push_back(weight(g, {4 * H}));
}

RecurrentWeights weights_at(Args a, std::size_t at) { return {a[at], a[at + 1], a[at + 2], a[at + 3]}; }

// x [B, T, In], then `states` initial states (h, c), then per layer and direction 4 weights.
Inputs stack_inputs(Generator& g, std::int64_t layers, std::int64_t dirs, std::int64_t states) {
  Inputs in{normal(g, {B, T, In})};
  for (std::int64_t k = 0; k < 2 * states; ++k) in.push_back(mul_scalar(normal(g, {B, H}), 0.5));
  for (std::int64_t l = 0; l < layers; ++l)
    for (std::int64_t d = 0; d < dirs; ++d) add_weights(in, g, l == 0 ? In : dirs * H);
  return in;
}

// The stack's output and every final state, flattened into one [B, ·] matrix.
Var run_stack(Args a, std::int64_t layers, bool bidirectional, std::int64_t states, RecurrentImpl impl) {
  const std::int64_t dirs = bidirectional ? 2 : 1;
  std::vector<LSTMState> initial;
  for (std::int64_t k = 0; k < states; ++k) initial.push_back({a[1 + 2 * k], a[2 + 2 * k]});
  initial.resize(states ? static_cast<std::size_t>(layers * dirs) : 0);  // the layers after: zeros
  std::vector<RecurrentWeights> w;
  for (std::int64_t k = 0; k < layers * dirs; ++k) w.push_back(weights_at(a, 1 + 2 * states + 4 * k));
  Generator dropout_gen(11);  // the same mask at every evaluation
  const LSTMOptions options{.num_layers = layers, .bidirectional = bidirectional, .dropout = 0.3, .residual = true,
                            .impl = impl, .dtype = f64, .dropout_generator = &dropout_gen};
  LSTMResult r = recurrent_stack<LSTMCell>(a[0], w, initial, options, true, true);
  std::vector<Var> parts{reshape(r.output, {B, -1})};
  for (const LSTMState& s : r.final) parts.insert(parts.end(), {s.h, s.c});
  return concat(parts, 1);
}

Inputs cell_inputs(Generator& g) {
  Inputs in{normal(g, {B, In}), mul_scalar(normal(g, {B, H}), 0.5), mul_scalar(normal(g, {B, H}), 0.5)};
  add_weights(in, g, In);
  return in;
}

Var run_cell(Args a, RecurrentImpl impl) {
  LSTMState s = lstm_cell(a[0], {a[1], a[2]}, weights_at(a, 3), impl);
  return concat({s.h, s.c}, 1);
}

}  // namespace

std::vector<OpCase> recurrent_op_cases() {
  std::vector<OpCase> t;
  t.push_back({"lstm_cell", 2, cell_inputs, [](Args a) { return run_cell(a, RecurrentImpl::composite); }});
  t.push_back({"lstm_cell_fused", 1, cell_inputs, [](Args a) { return run_cell(a, RecurrentImpl::fused); }});
  auto lstm_in = [](Generator& g) { return stack_inputs(g, 2, 1, 1); };
  t.push_back({"lstm", 2, lstm_in, [](Args a) { return run_stack(a, 2, false, 1, RecurrentImpl::composite); }});
  t.push_back({"lstm_fused", 1, lstm_in, [](Args a) { return run_stack(a, 2, false, 1, RecurrentImpl::fused); }});
  auto bilstm_in = [](Generator& g) { return stack_inputs(g, 2, 2, 2); };
  t.push_back({"bilstm", 2, bilstm_in, [](Args a) { return run_stack(a, 2, true, 2, RecurrentImpl::composite); }});
  t.push_back({"bilstm_fused", 1, bilstm_in, [](Args a) { return run_stack(a, 2, true, 2, RecurrentImpl::fused); }});
  return t;
}

}  // namespace mograd
