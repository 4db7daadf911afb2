#include "layers/gru_cell.h"

#include "autograd/ops.h"
#include "layers/gru_kernels.h"

namespace mograd {
namespace {

// The composite step: gi [B, 3H], h [B, H] or undefined (zeros; then gh is b_hh alone).
GRUState gates_composite(const Var& gi, const Var& h, const RecurrentWeights& w) {
  const std::int64_t H = w.w_hh.size(0);
  Var gh = h.defined() ? matmul(h, w.w_hh) + w.b_hh : w.b_hh;
  std::vector<Var> i = split(gi, 1, {H, H, H}), g = split(gh, gh.rank() - 1, {H, H, H});
  Var r = sigmoid(i[0] + g[0]), z = sigmoid(i[1] + g[1]);
  Var n = tanh(i[2] + r * g[2]);
  // (1 − z)⊙n + z⊙h, written n + z⊙(h − n): one op fewer, and no constant 1.
  return {h.defined() ? n + z * (h - n) : n - z * n};
}

}  // namespace

GRUState gru_cell(const Var& x, const GRUState& state, const RecurrentWeights& w, RecurrentImpl impl) {
  return GRUCell::step(matmul(x, w.w_ih) + w.b_ih, state, w, impl);
}

GRUCell::GRUCell(std::int64_t in, std::int64_t hidden, Generator& gen, RecurrentCellOptions options)
    : RecurrentCell("GRUCell", 3, in, hidden, gen, options) {}

void GRUCell::check_state(const char* who, const GRUState& state, std::int64_t batch, std::int64_t hidden, Dtype dtype,
                          const std::string& which) {
  check_state_part(who, state.h, "h", batch, hidden, dtype, which);
}

GRUState GRUCell::forward(const Var& x, const GRUState& state) {
  check_input(x);
  check_state("GRUCell", state, x.size(0), hidden_size(), x.dtype());
  return gru_cell(x, state, weights(), impl());
}

Var GRUCell::project(const Var& x, const RecurrentWeights& w) { return matmul(x, w.w_ih) + w.b_ih; }

GRUState GRUCell::step(const Var& gi, const GRUState& state, const RecurrentWeights& w, RecurrentImpl impl) {
  if (impl == RecurrentImpl::composite) return gates_composite(gi, state.h, w);
  const std::int64_t B = gi.size(0), H = w.w_hh.size(0);
  return {reshape(gru_fused(reshape(gi, {B, 1, 3 * H}), state.h, w.w_hh, w.b_hh, false), {B, H})};
}

RecurrentResult<GRUState> GRUCell::layer(const Var& x, std::span<const RecurrentWeights> w,
                                         std::span<const GRUState> initial, RecurrentImpl impl, bool want_final) {
  if (impl == RecurrentImpl::composite) return composite_layer<GRUCell>(x, w, initial, impl);
  const std::int64_t B = x.size(0), T = x.size(1), H = w[0].w_hh.size(0);
  RecurrentResult<GRUState> layer;
  std::vector<Var> outs;
  for (std::size_t d = 0; d < w.size(); ++d) {
    const bool reverse = d == 1;
    Var y = gru_fused(project(x, w[d]), initial.empty() ? Var() : initial[d].h, w[d].w_hh, w[d].b_hh, reverse);
    const std::int64_t t_last = reverse ? 0 : T - 1;
    if (want_final) layer.final.push_back({reshape(slice(y, 1, t_last, t_last + 1), {B, H})});
    outs.push_back(y);
  }
  layer.output = outs.size() == 1 ? outs[0] : concat(outs, 2);
  return layer;
}

}  // namespace mograd
