#pragma once
// A recurrent stack over whole sequences, written once for any cell: [B, T, in] ->
// [B, T, D·H], D = 2 when bidirectional. LSTM (layers/lstm.h) and GRU (layers/gru.h) are
// this stack with their cell plugged in.
//
// Stacked: layer l > 0 reads layer l−1's output. Per layer:
//   y_l = Cell_l(x_l)                      [B, T, D·H]; the reverse direction reads time
//                                          backwards and its h_t stays at time t
//   y_l = y_l + x_l        with residual, on every layer whose input size equals D·H
//                          (Martinez et al. 2017). A layer whose sizes differ — the first,
//                          when in ≠ D·H — has no residual: a projection would add weights
//                          the thesis does not describe.
//   x_{l+1} = dropout(y_l) between layers (not after the last), training mode only:
//                          inverted dropout, a 0/1 mask scaled by 1/(1−p) (activations.h),
//                          drawn from the generator in RecurrentOptions.
// Initial states are given (or zeros) and final states returned per layer and direction,
// index l·D + d; a direction's final state is the one after the last step it ran (t = T−1
// forward, t = 0 reverse).
//
// How a cell plugs in: the stack is a template over the cell class, which provides, as
// static members,
//   using State                     the recurrent state ({h, c}, {h}); an undefined part means zeros
//   layer_name                      "LSTM": the layers are named "LSTM" and "BiLSTM"
//   check_state(who, s, B, H, dtype, which)   "[who] ..." errors for a state of the wrong shape
//   hidden_of(s)                    h, the layer's output at a step
//   project(x, w)                   [B, T, in] -> [B, T, G·H]: the input's part of every step
//                                   in one matmul (hoisted out of the time loop)
//   step(projected_t, s, w, impl)   one step from the projected input [B, G·H]
//   layer(x, w, initial, impl, want_final)   one layer, all its directions: composite_layer
//                                   below, or the cell's own fused sequence kernel
// A template rather than a virtual interface because the states differ in type: callers
// read result.final[k].c by name, and a common interface would have to erase them into a
// vector of Vars found by index. The time loop is inlined per cell; nothing is dispatched
// per step.
//
// Parameters of a stack: child "l" holds layer l's forward direction, "l_reverse" its
// reverse direction, each a cell (layers/recurrent_cell.h), so names read "0.w_ih",
// "0_reverse.w_hh", ...
#include <fmt/format.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "autograd/ops.h"
#include "layers/recurrent_cell.h"

namespace mograd {

// What a stack does besides its weights; LSTMOptions and GRUOptions are this struct.
struct RecurrentOptions {
  std::int64_t num_layers = 1;
  bool bidirectional = false;
  double dropout = 0.0;  // between layers, training mode only
  bool residual = false;
  RecurrentImpl impl = RecurrentImpl::fused;
  Dtype dtype = Dtype::f32;
  // Draws the dropout masks; default_generator() when null. Held by pointer: it must
  // outlive the layer (one seeded, checkpointed generator can drive a whole run).
  Generator* dropout_generator = nullptr;
};

// `options` with bidirectional set: what BiLSTM and BiGRU construct their stack with.
inline RecurrentOptions bidirectional(RecurrentOptions options) {
  options.bidirectional = true;
  return options;
}

// The output sequence and, per layer and direction (index l·D + d), the final state.
template <class State> struct RecurrentResult {
  Var output;  // [B, T, D·H]
  std::vector<State> final;
};

// T−1, ..., 0: the composite reverse direction runs on the time-reversed sequence.
std::vector<std::int64_t> reversed_time(std::int64_t T);

// One composite direction of one layer: x [B, T, in] -> h_t for every t [B, T, H], and the
// final state. The reverse direction runs on the time-reversed sequence (index_select) and
// reverses back.
template <class Cell>
RecurrentResult<typename Cell::State> composite_direction(const Var& x_in, const RecurrentWeights& w,
                                                          const typename Cell::State& initial, bool reverse,
                                                          RecurrentImpl impl) {
  const std::int64_t B = x_in.size(0), T = x_in.size(1), H = w.w_hh.size(0);
  const std::vector<std::int64_t> rev = reverse ? reversed_time(T) : std::vector<std::int64_t>{};
  Var x = reverse ? index_select(x_in, 1, rev) : x_in;
  Var projected = Cell::project(x, w);  // [B, T, G·H]
  const std::int64_t G = projected.size(2);
  typename Cell::State state = initial;
  std::vector<Var> hs;
  hs.reserve(static_cast<std::size_t>(T));
  for (std::int64_t t = 0; t < T; ++t) {
    state = Cell::step(reshape(slice(projected, 1, t, t + 1), {B, G}), state, w, impl);
    hs.push_back(reshape(Cell::hidden_of(state), {B, 1, H}));
  }
  Var out = concat(hs, 1);
  return {reverse ? index_select(out, 1, rev) : out, {state}};
}

// One layer of composite directions (w.size() of them, the second reverse), outputs
// concatenated on the channel axis.
template <class Cell>
RecurrentResult<typename Cell::State> composite_layer(const Var& x, std::span<const RecurrentWeights> w,
                                                      std::span<const typename Cell::State> init, RecurrentImpl impl) {
  RecurrentResult<typename Cell::State> layer;
  std::vector<Var> outs;
  for (std::size_t d = 0; d < w.size(); ++d) {
    auto r = composite_direction<Cell>(x, w[d], init.empty() ? typename Cell::State{} : init[d], d == 1, impl);
    outs.push_back(r.output);
    layer.final.push_back(r.final[0]);
  }
  layer.output = w.size() == 1 ? outs[0] : concat(outs, 2);
  return layer;
}

// The stack's sizes: options.num_layers × D weights, and no initial states (zeros) or one
// per weight.
void check_stack_sizes(const RecurrentOptions& options, std::size_t weights, std::size_t initial);

// What runs between layer l and the next: the residual, then dropout unless l is the last.
Var between_layers(const Var& y, const Var& input, const RecurrentOptions& options, bool training, bool last, Generator& gen);

// The stack as a function of its weights (weights[l·D + d]), so that gradient checks can
// make them inputs. `initial` is empty (zeros) or one state per layer and direction. Final
// states are computed only with want_final (a fused layer may pay for them: the LSTM's
// packs c_T into its node's output, one copy of the output sequence).
template <class Cell>
RecurrentResult<typename Cell::State> recurrent_stack(const Var& x, std::span<const RecurrentWeights> weights,
                                                      std::span<const typename Cell::State> initial,
                                                      const RecurrentOptions& options, bool training,
                                                      bool want_final = false) {
  check_stack_sizes(options, weights.size(), initial.size());
  const std::size_t D = options.bidirectional ? 2 : 1, L = weights.size() / D;
  Generator& gen = options.dropout_generator ? *options.dropout_generator : default_generator();
  RecurrentResult<typename Cell::State> result;
  Var input = x;
  for (std::size_t l = 0; l < L; ++l) {
    auto layer = Cell::layer(input, weights.subspan(l * D, D), initial.empty() ? initial : initial.subspan(l * D, D),
                             options.impl, want_final);
    if (want_final) result.final.insert(result.final.end(), layer.final.begin(), layer.final.end());
    input = between_layers(layer.output, input, options, training, l + 1 == L, gen);
  }
  result.output = input;
  return result;
}

// The checks and the description every stack module shares (the non-template part of
// Recurrent below).
void check_stack_options(const std::string& name, std::int64_t in, std::int64_t hidden, const RecurrentOptions& options);
void check_sequence_input(const std::string& name, const Var& x, std::int64_t in, Dtype dtype);
std::string describe_stack(const std::string& name, std::int64_t in, std::int64_t out, const RecurrentOptions& options);

// The stack as a module: one cell per layer and direction, registered as "l" and
// "l_reverse".
template <class Cell> class Recurrent : public UnaryModule {
 public:
  using State = typename Cell::State;
  using Result = RecurrentResult<State>;

  Recurrent(std::int64_t in, std::int64_t hidden, Generator& gen, RecurrentOptions options = {})
      : in_(in), hidden_(hidden), options_(options) {
    check_stack_options(name(), in, hidden, options);
    for (std::int64_t l = 0; l < options.num_layers; ++l)
      for (std::int64_t d = 0; d < directions(); ++d) {
        auto cell = std::make_shared<Cell>(l == 0 ? in : output_size(), hidden, gen,
                                           RecurrentCellOptions{options.impl, options.dtype});
        cells_.push_back(register_module(d == 0 ? std::to_string(l) : std::to_string(l) + "_reverse", cell));
      }
  }

  // x [B, T, in] -> [B, T, D·H], starting from zeros.
  Var forward(const Var& x) override { return run(x, {}, false).output; }
  // From the given initial states (one per layer and direction, index l·D + d; empty for
  // zeros), returning the final states too.
  Result forward(const Var& x, const std::vector<State>& initial) { return run(x, initial, true); }
  std::string describe() const override { return describe_stack(name(), in_, output_size(), options_); }

  std::int64_t input_size() const { return in_; }
  std::int64_t hidden_size() const { return hidden_; }
  std::int64_t num_layers() const { return options_.num_layers; }
  std::int64_t directions() const { return options_.bidirectional ? 2 : 1; }
  std::int64_t output_size() const { return directions() * hidden_; }
  const RecurrentOptions& options() const { return options_; }
  void set_impl(RecurrentImpl impl) { options_.impl = impl; }
  // Layer l, direction d (0 forward, 1 reverse).
  Cell& cell(std::int64_t layer, std::int64_t direction = 0) { return *cells_[layer * directions() + direction]; }
  std::vector<RecurrentWeights> weights() const {
    std::vector<RecurrentWeights> w;
    for (const auto& c : cells_) w.push_back(c->weights());
    return w;
  }

 private:
  std::string name() const { return (options_.bidirectional ? "Bi" : "") + std::string(Cell::layer_name); }

  Result run(const Var& x, const std::vector<State>& initial, bool want_final) {
    check_sequence_input(name(), x, in_, options_.dtype);
    if (!initial.empty()) {
      if (initial.size() != cells_.size())
        fail("[{}] expected {} initial states ({} layers × {} directions), got {}", name(), cells_.size(),
             options_.num_layers, directions(), initial.size());
      for (std::size_t k = 0; k < initial.size(); ++k)
        Cell::check_state(name().c_str(), initial[k], x.size(0), hidden_, x.dtype(), fmt::format("initial {} ", k));
    }
    return recurrent_stack<Cell>(x, weights(), initial, options_, is_training(), want_final);
  }

  std::int64_t in_, hidden_;
  RecurrentOptions options_;
  std::vector<std::shared_ptr<Cell>> cells_;
};

}  // namespace mograd
