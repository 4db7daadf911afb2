#pragma once
// What every recurrent cell of mograd has in common (LSTMCell, GRUCell): the choice of
// implementation, the four parameters and their PyTorch initialisation, and the checks of
// a step's input. A cell adds its gate math and its state type (layers/lstm_cell.h,
// layers/gru_cell.h); layers/recurrent_stack.h builds sequence layers from either.
//
// Parameters, for a cell of G gates (LSTM 4, GRU 3) and H hidden units, stored [in, G·H]
// and [H, G·H] like Linear ([in, out]: PyTorch stores the transposes), initialised
// U(−1/√H, 1/√H) like PyTorch; names w_ih, w_hh, b_ih, b_hh.
#include <string>

#include "layers/module.h"
#include "tensor/random.h"

namespace mograd {

// composite: autograd ops, the reference, differentiable to any order. fused: hand-written
// nodes with a tensor backward, first order only (a second-order gradient through one raises
// the engine's error naming the node).
enum class RecurrentImpl { fused, composite };

// Which cell a model's recurrent layers use, where a model offers the choice (train's
// `--cell`); names "lstm" and "gru", parse_recurrent_cell's errors list them.
enum class RecurrentCellKind { lstm, gru };
const char* recurrent_cell_name(RecurrentCellKind kind);
RecurrentCellKind parse_recurrent_cell(const std::string& name);

// One direction of one layer: the cell's parameters as Vars (so that gradient checks can
// make them inputs).
struct RecurrentWeights {
  Var w_ih, w_hh, b_ih, b_hh;  // [in, G·H], [H, G·H], [G·H], [G·H]
};

struct RecurrentCellOptions {
  RecurrentImpl impl = RecurrentImpl::fused;
  Dtype dtype = Dtype::f32;
};

class RecurrentCell : public Module {
 public:
  std::string describe() const override;

  std::int64_t input_size() const { return in_; }
  std::int64_t hidden_size() const { return hidden_; }
  RecurrentImpl impl() const { return impl_; }
  void set_impl(RecurrentImpl impl) { impl_ = impl; }
  RecurrentWeights weights() const { return {*w_ih_, *w_hh_, *b_ih_, *b_hh_}; }
  Var& w_ih() { return *w_ih_; }
  Var& w_hh() { return *w_hh_; }
  Var& b_ih() { return *b_ih_; }
  Var& b_hh() { return *b_hh_; }

  // "[who] ..." errors for one part of a state ("h", "c") of the wrong shape or dtype;
  // undefined (zeros) passes. `which` names the state in a stack ("initial 3 ").
  static void check_state_part(const char* who, const Var& v, const char* part, std::int64_t batch, std::int64_t hidden,
                               Dtype dtype, const std::string& which);

 protected:
  // `name` is the class's ("LSTMCell"), for errors and describe().
  RecurrentCell(const char* name, std::int64_t gates, std::int64_t in, std::int64_t hidden, Generator& gen,
                RecurrentCellOptions options);
  // x must be [B, in] of the weights' dtype.
  void check_input(const Var& x) const;

 private:
  const char* name_;
  std::int64_t in_, hidden_;
  RecurrentImpl impl_;
  Var *w_ih_, *w_hh_, *b_ih_, *b_hh_;
};

}  // namespace mograd
