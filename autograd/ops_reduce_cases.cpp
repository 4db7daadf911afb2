// The gradient-check cases of autograd/ops_reduce.cpp: the reductions and broadcasting, each once, with
// float64 sample inputs (autograd/op_table.h says what a case holds).
#include "autograd/op_table.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

using namespace op_case;

std::vector<OpCase> reduce_op_cases() {
  std::vector<OpCase> t;
  // Reductions and broadcasting
  t.push_back({"sum", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 2})}; }, [](Args a) { return sum(a[0], {0, 2}); }});
  t.push_back({"mean", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return mean(a[0], {1}, true); }});
  t.push_back({"max", 2, [](Generator& g) { return Inputs{normal(g, {3, 4})}; }, [](Args a) { return max(a[0], {1}); }});
  t.push_back({"expand", 2, [](Generator& g) { return Inputs{normal(g, {3, 1})}; }, [](Args a) { return expand(a[0], {2, 3, 4}); }});
  t.push_back({"sum_to", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4})}; }, [](Args a) { return sum_to(a[0], {3, 1}); }});
  return t;
}

}  // namespace mograd
