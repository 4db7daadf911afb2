#pragma once
// LSTM over whole sequences: the recurrent stack (layers/recurrent_stack.h: layers,
// directions, residuals, dropout, states) with LSTMCell (layers/lstm_cell.h) plugged in.
// [B, T, in] -> [B, T, D·H].
//
// RecurrentImpl::fused (the default) runs each layer as ONE node over all T steps
// (layers/lstm_kernels.h: the input projection of all steps in one GEMM, per step only
// h·W_hh, the weight gradients one GEMM each over all steps, both directions in one
// node); first order only. RecurrentImpl::composite loops composite cells built from
// autograd ops (the input projection still hoisted into one matmul): the reference the
// fused path is tested against, and the path for gradients of gradients.
//
// Parameters: "0.w_ih", "0_reverse.w_hh", ... (LSTMCell: w_ih [in_l, 4H], w_hh [H, 4H],
// b_ih, b_hh [4H]).
#include "layers/lstm_cell.h"

namespace mograd {

using LSTMOptions = RecurrentOptions;
using LSTMResult = RecurrentResult<LSTMState>;

class LSTM : public Recurrent<LSTMCell> {
 public:
  using Recurrent::Recurrent;
};

// The bidirectional LSTM (the ch. 6 generator: 2 layers, 128 hidden, dropout 0.3): an LSTM
// with options.bidirectional set, output [B, T, 2H].
class BiLSTM : public LSTM {
 public:
  BiLSTM(std::int64_t in, std::int64_t hidden, Generator& gen, LSTMOptions options = {})
      : LSTM(in, hidden, gen, bidirectional(options)) {}
};

}  // namespace mograd
