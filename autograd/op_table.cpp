#include "autograd/op_table.h"

#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"

namespace mograd {

Tensor op_case::normal(Generator& g, const Shape& s, double stddev) { return rand_normal(s, 0.0, stddev, g, f64); }
Tensor op_case::positive(Generator& g, const Shape& s) { return rand_uniform(s, 0.5, 2.0, g, f64); }
Tensor op_case::off_zero(Generator& g, const Shape& s) {
  Tensor magnitude = rand_uniform(s, 0.2, 1.2, g, f64);
  Tensor sign = add_scalar(mul_scalar(rand_bernoulli(s, 0.5, g, f64), 2.0), -1.0);
  return mul(magnitude, sign);
}

namespace {

using namespace op_case;

std::vector<OpCase> build() {
  std::vector<OpCase> t;
  auto add_case = [&](std::string name, int order, std::function<Inputs(Generator&)> in, VarFunction fn) {
    t.push_back({std::move(name), order, std::move(in), std::move(fn)});
  };
  // Elementwise, binary (with broadcasting)
  add_case("add", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {3})}; }, [](Args a) { return a[0] + a[1]; });
  add_case("sub", 2, [](Generator& g) { return Inputs{normal(g, {2, 1, 3}), normal(g, {2, 2, 1})}; },
           [](Args a) { return a[0] - a[1]; });
  add_case("mul", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {2, 1})}; }, [](Args a) { return a[0] * a[1]; });
  add_case("div", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), off_zero(g, {3})}; }, [](Args a) { return a[0] / a[1]; });
  add_case("pow", 2, [](Generator& g) { return Inputs{positive(g, {2, 3}), normal(g, {2, 3})}; },
           [](Args a) { return pow(a[0], a[1]); });
  // Elementwise, with a scalar
  add_case("add_scalar", 2, [](Generator& g) { return Inputs{normal(g, {4})}; }, [](Args a) { return a[0] + 1.5; });
  add_case("mul_scalar", 2, [](Generator& g) { return Inputs{normal(g, {4})}; }, [](Args a) { return a[0] * -2.5; });
  add_case("pow_scalar", 2, [](Generator& g) { return Inputs{positive(g, {2, 3})}; }, [](Args a) { return pow(a[0], 2.7); });
  // Elementwise, unary
  add_case("neg", 2, [](Generator& g) { return Inputs{normal(g, {5})}; }, [](Args a) { return -a[0]; });
  add_case("exp", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return exp(a[0]); });
  add_case("log", 2, [](Generator& g) { return Inputs{positive(g, {2, 3})}; }, [](Args a) { return log(a[0]); });
  add_case("sqrt", 2, [](Generator& g) { return Inputs{positive(g, {2, 3})}; }, [](Args a) { return sqrt(a[0]); });
  add_case("abs", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return abs(a[0]); });
  add_case("square", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return square(a[0]); });
  add_case("sigmoid", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return sigmoid(a[0]); });
  add_case("tanh", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return tanh(a[0]); });
  add_case("relu", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return relu(a[0]); });
  add_case("leaky_relu", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return leaky_relu(a[0], 0.2); });
  add_case("elu", 2, [](Generator& g) { return Inputs{off_zero(g, {2, 3})}; }, [](Args a) { return elu(a[0], 0.7); });
  add_case("clamp", 2, [](Generator& g) { return Inputs{mul_scalar(off_zero(g, {2, 4}), 2.0)}; },
           [](Args a) { return clamp(a[0], -1.0, 1.0); });
  add_case("where", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {3})}; },
           [](Args a) {
             Tensor cond = Tensor::from({1, 0, 1, 0, 0, 1}, {2, 3}, f64);
             return where(cond, a[0], a[1]);
           });
  // Reductions and broadcasting
  add_case("sum", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 2})}; }, [](Args a) { return sum(a[0], {0, 2}); });
  add_case("mean", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return mean(a[0], {1}, true); });
  add_case("max", 2, [](Generator& g) { return Inputs{normal(g, {3, 4})}; }, [](Args a) { return max(a[0], {1}); });
  add_case("expand", 2, [](Generator& g) { return Inputs{normal(g, {3, 1})}; }, [](Args a) { return expand(a[0], {2, 3, 4}); });
  add_case("sum_to", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4})}; }, [](Args a) { return sum_to(a[0], {3, 1}); });
  // Linear algebra
  add_case("matmul", 2, [](Generator& g) { return Inputs{normal(g, {3, 4}), normal(g, {4, 2})}; },
           [](Args a) { return matmul(a[0], a[1]); });
  add_case("matmul_transposed", 2, [](Generator& g) { return Inputs{normal(g, {4, 3}), normal(g, {2, 4})}; },
           [](Args a) { return mm(a[0], a[1], true, true); });
  add_case("matmul_batched", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4}), normal(g, {2, 4, 2})}; },
           [](Args a) { return matmul(a[0], a[1]); });
  // Layout
  add_case("reshape", 2, [](Generator& g) { return Inputs{normal(g, {2, 6})}; }, [](Args a) { return square(reshape(a[0], {3, -1})); });
  add_case("permute", 2, [](Generator& g) { return Inputs{normal(g, {2, 3, 4})}; },
           [](Args a) { return square(permute(a[0], {2, 0, 1})); });
  add_case("transpose", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return square(transpose(a[0], 0, 1)); });
  add_case("concat", 2, [](Generator& g) { return Inputs{normal(g, {2, 3}), normal(g, {2, 2})}; },
           [](Args a) { return square(concat({a[0], a[1]}, 1)); });
  add_case("slice", 2, [](Generator& g) { return Inputs{normal(g, {3, 5})}; }, [](Args a) { return square(slice(a[0], 1, 1, 4)); });
  add_case("pad", 2, [](Generator& g) { return Inputs{normal(g, {2, 3})}; }, [](Args a) { return square(pad(a[0], 0, 1, 2)); });
  add_case("index_select", 2, [](Generator& g) { return Inputs{normal(g, {4, 2})}; },
           [](Args a) { return square(index_select(a[0], 0, {3, 0, 3, 1})); });
  add_case("index_add", 2, [](Generator& g) { return Inputs{normal(g, {3, 2})}; },
           [](Args a) { return square(index_add({4, 2}, 0, {2, 0, 2}, a[0])); });
  // Convolution
  add_case("conv1d", 2, [](Generator& g) { return Inputs{normal(g, {2, 6, 3}), normal(g, {3, 3, 2}), normal(g, {2})}; },
           [](Args a) { return conv1d(a[0], a[1], a[2], {.stride = 1, .padding = 1, .dilation = 1}); });
  add_case("conv1d_strided", 2, [](Generator& g) { return Inputs{normal(g, {2, 9, 2}), normal(g, {3, 2, 3})}; },
           [](Args a) { return conv1d(a[0], a[1], Var(), {.stride = 2, .padding = 2, .dilation = 2}); });
  add_case("conv1d_input_grad", 2, [](Generator& g) { return Inputs{normal(g, {2, 4, 2}), normal(g, {3, 3, 2})}; },
           [](Args a) { return conv1d_input_grad(a[0], a[1], 8, {.stride = 2, .padding = 1, .dilation = 1}); });
  add_case("conv1d_weight_grad", 2, [](Generator& g) { return Inputs{normal(g, {2, 8, 3}), normal(g, {2, 4, 2})}; },
           [](Args a) { return conv1d_weight_grad(a[0], a[1], 3, {.stride = 2, .padding = 1, .dilation = 1}); });
  return t;
}

}  // namespace

const std::vector<OpCase>& op_table() {
  static const std::vector<OpCase> table = build();
  return table;
}

const OpCase* find_op(const std::vector<OpCase>& table, const std::string& name) {
  for (const OpCase& op : table)
    if (op.name == name) return &op;
  return nullptr;
}

GradcheckResult check_op(const OpCase& op, int order, std::uint64_t seed) {
  if (order < 1 || order > op.max_order) fail("[gradcheck] '{}' supports orders 1 to {}, not {}", op.name, op.max_order, order);
  Generator gen(seed);
  std::vector<Tensor> inputs = op.inputs(gen);
  return order == 1 ? gradcheck(op.fn, inputs) : gradgradcheck(op.fn, inputs, gen);
}

}  // namespace mograd
