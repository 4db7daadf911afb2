#include "layers/lstm.h"

#include "autograd/ops.h"
#include "layers/lstm_kernels.h"

namespace mograd {
namespace {

// One fused layer (both directions in one node); final states sliced from its output.
LSTMResult fused_layer(const Var& x, std::span<const RecurrentWeights> w, std::span<const LSTMState> init,
                       bool want_final) {
  const std::int64_t D = static_cast<std::int64_t>(w.size()), B = x.size(0), T = x.size(1), H = w[0].w_hh.size(0);
  std::vector<LstmDirectionVars> dirs;
  for (std::int64_t d = 0; d < D; ++d) {
    LSTMState s = init.empty() ? LSTMState{} : init[d];
    dirs.push_back({{w[d].w_ih, w[d].w_hh, w[d].b_ih, w[d].b_hh, s.h, s.c}, /*reverse=*/d == 1});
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

LSTMResult LSTMCell::layer(const Var& x, std::span<const RecurrentWeights> w, std::span<const LSTMState> initial,
                           RecurrentImpl impl, bool want_final) {
  if (impl == RecurrentImpl::fused) return fused_layer(x, w, initial, want_final);
  return composite_layer<LSTMCell>(x, w, initial, impl);
}

}  // namespace mograd
