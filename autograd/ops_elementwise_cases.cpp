// The gradient-check cases of autograd/ops_elementwise.cpp: the elementwise ops (binary with broadcasting, with a scalar, unary), each once, with
// float64 sample inputs (autograd/op_table.h says what a case holds).
#include "autograd/op_table.h"
#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

using namespace op_case;

std::vector<OpCase> elementwise_op_cases() {
  std::vector<OpCase> t;
  // Elementwise, binary (with broadcasting)
  t.push_back({"add", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {3})}; }, [](Args a) { return a[0] + a[1]; }});
  t.push_back({"sub", 2, [](Generator& g) { return Inputs{normal(g, {2, 1, 3}), normal(g, {2, 2, 1})}; },
               [](Args a) { return a[0] - a[1]; }});
  t.push_back({"mul", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {2, 1})}; }, [](Args a) { return a[0] * a[1]; }});
  t.push_back({"div", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), off_zero(g, {3})}; }, [](Args a) { return a[0] / a[1]; }});
  t.push_back({"pow", 2, [](Generator& g) { return Inputs{positive(g, {2, 3}), normal(g, {2, 3})}; },
               [](Args a) { return pow(a[0], a[1]); }});
  // Elementwise, with a scalar
  t.push_back({"add_scalar", 2, [](Generator& g) { return Inputs{normal(g, {4})}; }, [](Args a) { return a[0] + 1.5; }});
  t.push_back({"mul_scalar", 2, [](Generator& g) { return Inputs{normal(g, {4})}; }, [](Args a) { return a[0] * -2.5; }});
  t.push_back({"pow_scalar", 2, [](Generator& g) { return Inputs{positive(g, {2, 3})}; }, [](Args a) { return pow(a[0], 2.7); }});
  // Elementwise, unary
  t.push_back({"neg", 2, [](Generator& g) { return Inputs{normal(g, {5})}; }, [](Args a) { return -a[0]; }});
  t.push_back({"exp", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return exp(a[0]); }});
  t.push_back({"log", 2, [](Generator& g) { return Inputs{positive(g, {2, 3})}; }, [](Args a) { return log(a[0]); }});
  t.push_back({"sqrt", 2, [](Generator& g) { return Inputs{positive(g, {2, 3})}; }, [](Args a) { return sqrt(a[0]); }});
  t.push_back({"abs", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return abs(a[0]); }});
  t.push_back({"square", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return square(a[0]); }});
  t.push_back({"sigmoid", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return sigmoid(a[0]); }});
  t.push_back({"tanh", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return tanh(a[0]); }});
  t.push_back({"relu", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return relu(a[0]); }});
  t.push_back({"leaky_relu", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return leaky_relu(a[0], 0.2); }});
  t.push_back({"elu", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return elu(a[0], 0.7); }});
  t.push_back({"clamp", 2, [](Generator& g) { return Inputs{mul_scalar(off_zero(g, {2, 4}), 2.0)}; },
               [](Args a) { return clamp(a[0], -1.0, 1.0); }});
  t.push_back({"where", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {3})}; },
               [](Args a) {
                 Tensor cond = Tensor::from({1, 0, 1, 0, 0, 1}, {2, 3}, f64);
                 return where(cond, a[0], a[1]);
               }});
  return t;
}

}  // namespace mograd
