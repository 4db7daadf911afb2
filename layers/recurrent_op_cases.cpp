// Gradient checks of the recurrent layers. Weights and initial states are the checked
// function's inputs (so gradients wrt the input, the states AND the weights are compared
// with finite differences). Sizes are tiny (B = 2, T = 5, in = 3, H = 4): a gradcheck costs
// one backward per output element and two forwards per input element. For each cell (lstm,
// gru):
//   <cell>_cell        composite cell, orders 1 and 2
//   <cell>_cell_fused  the fused step, order 1
//   <cell>             2 layers, residual (layer 1 only: layer 0 has in ≠ H), dropout between
//                      them (a fixed seed, so every evaluation draws the same mask), initial
//                      and final states; composite, orders 1 and 2
//   <cell>_fused       the same stack through the fused layer op, order 1
//   bi<cell>           2 bidirectional layers, residual (layer 1: 2H in, 2H out), initial
//                      states for both directions of layer 0; composite, orders 1 and 2
//   bi<cell>_fused     the same, fused, order 1
#include "autograd/ops.h"
#include "layers/gru.h"
#include "layers/lstm.h"
#include "layers/op_cases.h"
#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

using namespace op_case;
constexpr std::int64_t B = 2, T = 5, In = 3, H = 4;

// What the cases need to know of a cell: its gate count, its state's parts in order, and its
// one-step function.
template <class Cell> struct CaseCell;
template <> struct CaseCell<LSTMCell> {
  static constexpr std::int64_t gates = 4, state_parts = 2;
  static LSTMState state(Args a, std::size_t at) { return {a[at], a[at + 1]}; }
  static std::vector<Var> parts(const LSTMState& s) { return {s.h, s.c}; }
  static LSTMState step(const Var& x, const LSTMState& s, const RecurrentWeights& w, RecurrentImpl impl) {
    return lstm_cell(x, s, w, impl);
  }
};
template <> struct CaseCell<GRUCell> {
  static constexpr std::int64_t gates = 3, state_parts = 1;
  static GRUState state(Args a, std::size_t at) { return {a[at]}; }
  static std::vector<Var> parts(const GRUState& s) { return {s.h}; }
  static GRUState step(const Var& x, const GRUState& s, const RecurrentWeights& w, RecurrentImpl impl) {
    return gru_cell(x, s, w, impl);
  }
};

// Weights of moderate size keep the gates away from saturation, where every derivative
// is tiny and the check says little.
Tensor weight(Generator& g, const Shape& s) { return rand_uniform(s, -0.8, 0.8, g, f64); }

void add_weights(Inputs& in, Generator& g, std::int64_t layer_in, std::int64_t gates) {
  in.push_back(weight(g, {layer_in, gates * H}));
  in.push_back(weight(g, {H, gates * H}));
  in.push_back(weight(g, {gates * H}));
  in.push_back(weight(g, {gates * H}));
}

RecurrentWeights weights_at(Args a, std::size_t at) { return {a[at], a[at + 1], a[at + 2], a[at + 3]}; }

// x [B, T, In], then `states` initial states, then per layer and direction 4 weights.
template <class Cell> Inputs stack_inputs(Generator& g, std::int64_t layers, std::int64_t dirs, std::int64_t states) {
  Inputs in{normal(g, {B, T, In})};
  for (std::int64_t k = 0; k < CaseCell<Cell>::state_parts * states; ++k) in.push_back(mul_scalar(normal(g, {B, H}), 0.5));
  for (std::int64_t l = 0; l < layers; ++l)
    for (std::int64_t d = 0; d < dirs; ++d) add_weights(in, g, l == 0 ? In : dirs * H, CaseCell<Cell>::gates);
  return in;
}

// The stack's output and every final state, flattened into one [B, ·] matrix.
template <class Cell>
Var run_stack(Args a, std::int64_t layers, bool bidirectional, std::int64_t states, RecurrentImpl impl) {
  const std::int64_t dirs = bidirectional ? 2 : 1, parts = CaseCell<Cell>::state_parts;
  std::vector<typename Cell::State> initial;
  for (std::int64_t k = 0; k < states; ++k) initial.push_back(CaseCell<Cell>::state(a, 1 + parts * k));
  initial.resize(states ? static_cast<std::size_t>(layers * dirs) : 0);  // the layers after: zeros
  std::vector<RecurrentWeights> w;
  for (std::int64_t k = 0; k < layers * dirs; ++k) w.push_back(weights_at(a, 1 + parts * states + 4 * k));
  Generator dropout_gen(11);  // the same mask at every evaluation
  const RecurrentOptions options{.num_layers = layers, .bidirectional = bidirectional, .dropout = 0.3, .residual = true,
                                 .impl = impl, .dtype = f64, .dropout_generator = &dropout_gen};
  auto r = recurrent_stack<Cell>(a[0], w, initial, options, true, true);
  std::vector<Var> out{reshape(r.output, {B, -1})};
  for (const auto& s : r.final)
    for (const Var& v : CaseCell<Cell>::parts(s)) out.push_back(v);
  return concat(out, 1);
}

template <class Cell> Inputs cell_inputs(Generator& g) {
  Inputs in{normal(g, {B, In})};
  for (std::int64_t k = 0; k < CaseCell<Cell>::state_parts; ++k) in.push_back(mul_scalar(normal(g, {B, H}), 0.5));
  add_weights(in, g, In, CaseCell<Cell>::gates);
  return in;
}

template <class Cell> Var run_cell(Args a, RecurrentImpl impl) {
  const auto next = CaseCell<Cell>::step(a[0], CaseCell<Cell>::state(a, 1), weights_at(a, 1 + CaseCell<Cell>::state_parts), impl);
  return concat(CaseCell<Cell>::parts(next), 1);
}

// The six cases of one cell, named after it ("lstm", "gru").
template <class Cell> void add_cases(std::vector<OpCase>& t, const std::string& name) {
  constexpr RecurrentImpl composite = RecurrentImpl::composite, fused = RecurrentImpl::fused;
  t.push_back({name + "_cell", 2, cell_inputs<Cell>, [](Args a) { return run_cell<Cell>(a, composite); }});
  t.push_back({name + "_cell_fused", 1, cell_inputs<Cell>, [](Args a) { return run_cell<Cell>(a, fused); }});
  auto uni_in = [](Generator& g) { return stack_inputs<Cell>(g, 2, 1, 1); };
  t.push_back({name, 2, uni_in, [](Args a) { return run_stack<Cell>(a, 2, false, 1, composite); }});
  t.push_back({name + "_fused", 1, uni_in, [](Args a) { return run_stack<Cell>(a, 2, false, 1, fused); }});
  auto bi_in = [](Generator& g) { return stack_inputs<Cell>(g, 2, 2, 2); };
  t.push_back({"bi" + name, 2, bi_in, [](Args a) { return run_stack<Cell>(a, 2, true, 2, composite); }});
  t.push_back({"bi" + name + "_fused", 1, bi_in, [](Args a) { return run_stack<Cell>(a, 2, true, 2, fused); }});
}

}  // namespace

std::vector<OpCase> recurrent_op_cases() {
  std::vector<OpCase> t;
  add_cases<LSTMCell>(t, "lstm");
  add_cases<GRUCell>(t, "gru");
  return t;
}

}  // namespace mograd
