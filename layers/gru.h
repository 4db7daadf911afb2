#pragma once
// GRU over whole sequences: the recurrent stack (layers/recurrent_stack.h: layers,
// directions, residuals, dropout, states) with GRUCell (layers/gru_cell.h) plugged in.
// [B, T, in] -> [B, T, D·H]; the same numbers as torch.nn.GRU with batch_first=True
// (tests/train/test_pytorch_parity.cpp), whose weight_ih_l0 is our "0.w_ih" transposed.
//
// Both implementations hoist the input projection of all steps into one matmul;
// RecurrentImpl::fused (the default) then runs each direction as one "gru_fused" node over
// all steps (layers/gru_kernels.h; first order only), RecurrentImpl::composite loops a graph
// of autograd ops per step (the reference, and the path for gradients of gradients).
//
// Parameters: "0.w_ih", "0_reverse.w_hh", ... (GRUCell: w_ih [in_l, 3H], w_hh [H, 3H],
// b_ih, b_hh [3H]).
#include "layers/gru_cell.h"

namespace mograd {

using GRUOptions = RecurrentOptions;
using GRUResult = RecurrentResult<GRUState>;

class GRU : public Recurrent<GRUCell> {
 public:
  using Recurrent::Recurrent;
};

// A GRU with options.bidirectional set, output [B, T, 2H].
class BiGRU : public GRU {
 public:
  BiGRU(std::int64_t in, std::int64_t hidden, Generator& gen, GRUOptions options = {})
      : GRU(in, hidden, gen, bidirectional(options)) {}
};

}  // namespace mograd
