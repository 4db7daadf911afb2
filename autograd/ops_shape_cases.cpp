// The gradient-check cases of autograd/ops_shape.cpp: the layout ops, each once, with
// float64 sample inputs (autograd/op_table.h says what a case holds).
#include "autograd/op_table.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

using namespace op_case;

std::vector<OpCase> shape_op_cases() {
  std::vector<OpCase> t;
  // Layout
  t.push_back({"reshape", 2, [](Generator& g) { return Inputs{normal(g, {2, 6})}; }, [](Args a) { return square(reshape(a[0], {3, -1})); }});
  t.push_back({"permute", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4})}; },
               [](Args a) { return square(permute(a[0], {2, 0, 1})); }});
  t.push_back({"transpose", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return square(transpose(a[0], 0, 1)); }});
  t.push_back({"concat", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {2, 2})}; },
               [](Args a) { return square(concat({a[0], a[1]}, 1)); }});
  t.push_back({"slice", 2, [](Generator& g) { return Inputs{normal(g, {3, 5})}; }, [](Args a) { return square(slice(a[0], 1, 1, 4)); }});
  t.push_back({"pad", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return square(pad(a[0], 0, 1, 2)); }});
  t.push_back({"index_select", 2, [](Generator& g) { return Inputs{normal(g, {4, 2})}; },
               [](Args a) { return square(index_select(a[0], 0, {3, 0, 3, 1})); }});
  t.push_back({"index_add", 2, [](Generator& g) { return Inputs{normal(g, {3, 2})}; },
               [](Args a) { return square(index_add({4, 2}, 0, {2, 0, 2}, a[0])); }});
  return t;
}

}  // namespace mograd
