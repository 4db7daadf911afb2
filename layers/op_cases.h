#pragma once
// The gradient checks of the layers, registered beside autograd's op table so that the
// tests and `mograd gradcheck` cover every op and every layer from one list.
#include <vector>

#include "autograd/op_table.h"

namespace mograd {

std::vector<OpCase> basic_layer_op_cases();        // layers/basic_op_cases.cpp: Linear, losses
std::vector<OpCase> recurrent_op_cases();          // layers/recurrent_op_cases.cpp: LSTMCell, LSTM, BiLSTM
std::vector<OpCase> convolutional_op_cases();      // layers/convolutional_op_cases.cpp: Conv1D, pooling, BatchNorm, SpectralNorm, U-Net

// autograd's op_table() followed by every layer's cases.
const std::vector<OpCase>& all_op_cases();

}  // namespace mograd
