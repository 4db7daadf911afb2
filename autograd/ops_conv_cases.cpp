// The gradient-check cases of autograd/ops_conv.cpp: the convolution and its two gradients as ops of their own, each once, with
// float64 sample inputs (autograd/op_table.h says what a case holds).
#include "autograd/op_table.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

using namespace op_case;

std::vector<OpCase> conv_op_cases() {
  std::vector<OpCase> t;
  // Convolution
  t.push_back({"conv1d", 2, [](Generator& g) { return Inputs{normal(g, {2, 6, 3}), normal(g, {3, 3, 2}), normal(g, {2})}; },
               [](Args a) { return conv1d(a[0], a[1], a[2], {.stride = 1, .padding = 1, .dilation = 1}); }});
  t.push_back({"conv1d_strided", 2, [](Generator& g) { return Inputs{normal(g, {2, 9, 2}), normal(g, {3, 2, 3})}; },
               [](Args a) { return conv1d(a[0], a[1], Var(), {.stride = 2, .padding = 2, .dilation = 2}); }});
  t.push_back({"conv1d_input_grad", 2, [](Generator& g) { return Inputs{normal(g, {2, 4, 2}), normal(g, {3, 3, 2})}; },
               [](Args a) { return conv1d_input_grad(a[0], a[1], 8, {.stride = 2, .padding = 1, .dilation = 1}); }});
  t.push_back({"conv1d_weight_grad", 2, [](Generator& g) { return Inputs{normal(g, {2, 8, 3}), normal(g, {2, 4, 2})}; },
               [](Args a) { return conv1d_weight_grad(a[0], a[1], 3, {.stride = 2, .padding = 1, .dilation = 1}); }});
  return t;
}

}  // namespace mograd
