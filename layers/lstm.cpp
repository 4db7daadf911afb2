#include "layers/lstm.h"

#include <fmt/format.h>

#include "autograd/ops.h"
#include "layers/activations.h"
#include "layers/lstm_kernels.h"

namespace mograd {
namespace {

std::vector<std::int64_t> reversed_time(std::int64_t T) {
  std::vector<std::int64_t> idx(static_cast<std::size_t>(T));
  for (std::int64_t t = 0; t < T; ++t) idx[t] = T - 1 - t;
  return idx;
}

// One fused layer (both directions in one node); final states sliced from its output.
LSTMResult fused_layer(const Var& x, std::span<const LSTMWeights> w, std::span<const LSTMState> init, bool want_final) {
  const std::int64_t D = static_cast<std::int64_t>(w.size()), B = x.size(0), T = x.size(1), H = w[0].w_hh.size(0);
  std::vector<LstmDirectionVars> dirs;
  for (std::int64_t d = 0; d < D; ++d) {
    LSTMState s = init.empty() ? LSTMState{} : init[d];
    dirs.push_back({w[d].w_ih, w[d].w_hh, w[d].b_ih, w[d].b_hh, s.h, s.c, d == 1});
  }
  Var y = lstm_fused(x, dirs, want_final);
  if (!want_final) return {y, {}};
  LSTMResult r{slice(y, 1, 0, T), {}};
  Var cells = reshape(slice(y, 1, T, T + 1), {B, D * H});
  for (std::int64_t d = 0; d < D; ++d) {
    const std::int64_t t_last = d == 1 ? 0 : T - 1;
    Var h = reshape(slice(slice(r.output, 1, t_last, t_last + 1), 2, d * H, (d + 1) * H), {B, H});
    r.final.push_back({h, D == 1 ? cells : slice(cells, 1, d * H, (d + 1) * H)});
  }
  return r;
}

}  // namespace

LSTMResult lstm_layer_composite(const Var& x_in, const LSTMWeights& w, const LSTMState& initial, bool reverse) {
  const std::int64_t B = x_in.size(0), T = x_in.size(1), H = w.w_hh.size(0);
  const std::vector<std::int64_t> rev = reverse ? reversed_time(T) : std::vector<std::int64_t>{};
  Var x = reverse ? index_select(x_in, 1, rev) : x_in;
  // The input projection of all steps at once; per step only h·W_hh.
  Var projected = matmul(x, w.w_ih) + (w.b_ih + w.b_hh);  // [B, T, 4H]
  LSTMState state = initial;
  std::vector<Var> hs;
  hs.reserve(static_cast<std::size_t>(T));
  for (std::int64_t t = 0; t < T; ++t) {
    Var a = reshape(slice(projected, 1, t, t + 1), {B, 4 * H});
    if (state.h.defined()) a = a + matmul(state.h, w.w_hh);
    state = lstm_gates_composite(a, state.c);
    hs.push_back(reshape(state.h, {B, 1, H}));
  }
  Var out = concat(hs, 1);
  return {reverse ? index_select(out, 1, rev) : out, {state}};
}

LSTMResult lstm_stack(const Var& x, std::span<const LSTMWeights> weights, std::span<const LSTMState> initial,
                      const LSTMStackSpec& spec, bool want_final) {
  const std::size_t D = spec.bidirectional ? 2 : 1;
  if (weights.empty() || weights.size() % D != 0)
    fail("[lstm_stack] expected layers × {} directions of weights, got {}", D, weights.size());
  if (!initial.empty() && initial.size() != weights.size())
    fail("[lstm_stack] expected {} initial states (layers × directions), got {}", weights.size(), initial.size());
  const std::size_t L = weights.size() / D;
  Generator& gen = spec.dropout_generator ? *spec.dropout_generator : default_generator();
  LSTMResult result;
  Var input = x;
  for (std::size_t l = 0; l < L; ++l) {
    std::span<const LSTMWeights> w = weights.subspan(l * D, D);
    std::span<const LSTMState> init = initial.empty() ? initial : initial.subspan(l * D, D);
    LSTMResult layer;
    if (spec.impl == LSTMImpl::fused) {
      layer = fused_layer(input, w, init, want_final);
    } else {
      std::vector<Var> outs;
      for (std::size_t d = 0; d < D; ++d) {
        LSTMResult r = lstm_layer_composite(input, w[d], init.empty() ? LSTMState{} : init[d], d == 1);
        outs.push_back(r.output);
        layer.final.push_back(r.final[0]);
      }
      layer.output = D == 1 ? outs[0] : concat(outs, 2);
    }
    Var y = layer.output;
    if (spec.residual && input.size(2) == y.size(2)) y = y + input;
    if (l + 1 < L) y = dropout(y, spec.dropout, spec.training, gen);
    if (want_final) result.final.insert(result.final.end(), layer.final.begin(), layer.final.end());
    input = y;
  }
  result.output = input;
  if (!want_final) result.final.clear();
  return result;
}

LSTM::LSTM(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMOptions options)
    : in_(in), hidden_(hidden), options_(options) {
  if (in < 1 || hidden < 1) fail("[{}] sizes must be positive, got {} -> {}", name(), in, hidden);
  if (options.num_layers < 1) fail("[{}] needs at least one layer, got {}", name(), options.num_layers);
  if (!(options.dropout >= 0.0 && options.dropout < 1.0)) fail("[{}] dropout must be in [0, 1), got {}", name(), options.dropout);
  for (std::int64_t l = 0; l < options.num_layers; ++l)
    for (std::int64_t d = 0; d < directions(); ++d) {
      std::int64_t layer_in = l == 0 ? in : output_size();
      auto cell = std::make_shared<LSTMCell>(layer_in, hidden, gen, LSTMCellOptions{options.impl, options.dtype});
      cells_.push_back(register_module(d == 0 ? std::to_string(l) : std::to_string(l) + "_reverse", cell));
    }
}

BiLSTM::BiLSTM(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMOptions options)
    : LSTM(in, hidden, gen, [&] {
        options.bidirectional = true;
        return options;
      }()) {}

std::vector<LSTMWeights> LSTM::weights() const {
  std::vector<LSTMWeights> w;
  for (const auto& c : cells_) w.push_back(c->weights());
  return w;
}

LSTMResult LSTM::run(const Var& x, const std::vector<LSTMState>& initial, bool want_final) {
  if (x.rank() != 3 || x.size(2) != in_) fail("[{}] expected input [B, T, {}], got {}", name(), in_, x.shape().str());
  if (x.size(1) < 1) fail("[{}] expected at least one time step, got input {}", name(), x.shape().str());
  if (x.dtype() != options_.dtype)
    fail("[{}] input is {}, the weights are {}", name(), dtype_name(x.dtype()), dtype_name(options_.dtype));
  const std::size_t states = cells_.size();
  if (!initial.empty()) {
    if (initial.size() != states)
      fail("[{}] expected {} initial states ({} layers × {} directions), got {}", name(), states, options_.num_layers,
           directions(), initial.size());
    for (std::size_t k = 0; k < states; ++k)
      LSTMCell::check_state(name(), initial[k], x.size(0), hidden_, x.dtype(), fmt::format("initial {} ", k));
  }
  LSTMStackSpec spec{options_.bidirectional, options_.residual, options_.dropout, is_training(), options_.impl,
                     options_.dropout_generator};
  std::vector<LSTMWeights> w = weights();
  return lstm_stack(x, w, initial, spec, want_final);
}

Var LSTM::forward(const Var& x) { return run(x, {}, false).output; }

LSTMResult LSTM::forward(const Var& x, const std::vector<LSTMState>& initial) { return run(x, initial, true); }

std::string LSTM::describe() const {
  std::string extras;
  if (options_.num_layers > 1) extras += fmt::format(", {} layers", options_.num_layers);
  if (options_.dropout > 0.0) extras += fmt::format(", dropout {}", options_.dropout);
  if (options_.residual) extras += ", residual";
  if (options_.impl == LSTMImpl::composite) extras += ", composite";
  return fmt::format("{}({} -> {}{})", name(), in_, output_size(), extras);
}

}  // namespace mograd
