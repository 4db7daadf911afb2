// The gradient-check cases of autograd/ops_linalg.cpp: the matrix products, each once, with
// float64 sample inputs (autograd/op_table.h says what a case holds).
#include "autograd/op_table.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

using namespace op_case;

std::vector<OpCase> linalg_op_cases() {
  std::vector<OpCase> t;
  // Linear algebra
  t.push_back({"matmul", 2, [](Generator& g) { return Inputs{normal(g, {3, 4}), normal(g, {4, 2})}; },
               [](Args a) { return matmul(a[0], a[1]); }});
  t.push_back({"matmul_transposed", 2, [](Generator& g) { return Inputs{normal(g, {4, 3}), normal(g, {2, 4})}; },
               [](Args a) { return mm(a[0], a[1], true, true); }});
  t.push_back({"matmul_batched", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4}), normal(g, {2, 4, 2})}; },
               [](Args a) { return matmul(a[0], a[1]); }});
  return t;
}

}  // namespace mograd
