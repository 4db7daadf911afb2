#pragma once
// LSTM over whole sequences: [B, T, in] -> [B, T, D·H], D = 2 when bidirectional.
//
// Stacked: layer l > 0 reads layer l−1's output. Per layer (cells as in lstm_cell.h):
//   y_l = LSTM_l(x_l)                      [B, T, D·H]; the reverse direction reads time
//                                          backwards and its h_t stays at time t
//   y_l = y_l + x_l        with residual, on every layer whose input size equals D·H
//                          (Martinez et al. 2017). A layer whose sizes differ — the first,
//                          when in ≠ D·H — has no residual: a projection would add weights
//                          the thesis does not describe.
//   x_{l+1} = dropout(y_l) between layers (not after the last), training mode only:
//                          inverted dropout, a 0/1 mask scaled by 1/(1−p) (activations.h),
//                          drawn from the generator in LSTMOptions.
//
// LSTMImpl::fused (the default) runs each layer as ONE node over all T steps
// (layers/lstm_kernels.h: the input projection of all steps in one GEMM, per step only
// h·W_hh, the weight gradients one GEMM each over all steps, both directions in one
// node); first order only. LSTMImpl::composite loops composite cells built from autograd
// ops (the input projection still hoisted into one matmul): the reference the fused path
// is tested against, and the path for gradients of gradients. The composite reverse
// direction runs on the time-reversed sequence (index_select) and reverses back.
//
// Parameters: child "l" holds layer l's forward direction, "l_reverse" its reverse
// direction, each an LSTMCell (w_ih [in_l, 4H], w_hh [H, 4H], b_ih, b_hh [4H]), so names
// read "lstm.0.w_ih", "lstm.0_reverse.w_hh", ...
#include <memory>
#include <span>
#include <vector>

#include "layers/lstm_cell.h"

namespace mograd {

struct LSTMOptions {
  std::int64_t num_layers = 1;
  bool bidirectional = false;
  double dropout = 0.0;  // between layers, training mode only
  bool residual = false;
  LSTMImpl impl = LSTMImpl::fused;
  Dtype dtype = Dtype::f32;
  // Draws the dropout masks; default_generator() when null. Held by pointer: it must
  // outlive the layer (one seeded, checkpointed generator can drive a whole run).
  Generator* dropout_generator = nullptr;
};

// The output sequence and, per layer and direction (index l·D + d), the final state:
// the state after the last step the direction ran (t = T−1 forward, t = 0 reverse).
struct LSTMResult {
  Var output;                 // [B, T, D·H]
  std::vector<LSTMState> final;
};

// What a stack does besides its weights.
struct LSTMStackSpec {
  bool bidirectional = false;
  bool residual = false;
  double dropout = 0.0;
  bool training = false;
  LSTMImpl impl = LSTMImpl::fused;
  Generator* dropout_generator = nullptr;  // default_generator() when null
};

// The stack as a function of its weights (weights[l·D + d]), so that gradient checks can
// make them inputs. `initial` is empty (zeros) or one state per layer and direction. Final
// states are computed only with want_final (the fused path then packs c_T into its node's
// output, which costs one copy of the output sequence).
LSTMResult lstm_stack(const Var& x, std::span<const LSTMWeights> weights, std::span<const LSTMState> initial,
                      const LSTMStackSpec& spec, bool want_final = false);

// One composite layer in one direction: x [B, T, in] -> h_t for every t [B, T, H], and the
// final state.
LSTMResult lstm_layer_composite(const Var& x, const LSTMWeights& w, const LSTMState& initial, bool reverse);

class LSTM : public UnaryModule {
 public:
  LSTM(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMOptions options = {});

  // x [B, T, in] -> [B, T, D·H], starting from zeros.
  Var forward(const Var& x) override;
  // From the given initial states (one per layer and direction, index l·D + d; empty for
  // zeros), returning the final states too.
  LSTMResult forward(const Var& x, const std::vector<LSTMState>& initial);
  std::string describe() const override;

  std::int64_t input_size() const { return in_; }
  std::int64_t hidden_size() const { return hidden_; }
  std::int64_t num_layers() const { return options_.num_layers; }
  std::int64_t directions() const { return options_.bidirectional ? 2 : 1; }
  std::int64_t output_size() const { return directions() * hidden_; }
  const LSTMOptions& options() const { return options_; }
  void set_impl(LSTMImpl impl) { options_.impl = impl; }
  // Layer l, direction d (0 forward, 1 reverse).
  LSTMCell& cell(std::int64_t layer, std::int64_t direction = 0) { return *cells_[layer * directions() + direction]; }
  std::vector<LSTMWeights> weights() const;

 private:
  const char* name() const { return options_.bidirectional ? "BiLSTM" : "LSTM"; }
  LSTMResult run(const Var& x, const std::vector<LSTMState>& initial, bool want_final);

  std::int64_t in_, hidden_;
  LSTMOptions options_;
  std::vector<std::shared_ptr<LSTMCell>> cells_;
};

// The bidirectional LSTM (the ch. 6 generator: 2 layers, 128 hidden, dropout 0.3): an LSTM
// with options.bidirectional set, output [B, T, 2H].
class BiLSTM : public LSTM {
 public:
  BiLSTM(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMOptions options = {});
};

}  // namespace mograd
