#include "autograd/op_table.h"

#include "tensor/ops_elementwise.h"

namespace mograd {

Tensor op_case::normal(Generator& g, const Shape& s, double stddev) { return rand_normal(s, 0.0, stddev, g, f64); }
Tensor op_case::positive(Generator& g, const Shape& s) { return rand_uniform(s, 0.5, 2.0, g, f64); }
Tensor op_case::off_zero(Generator& g, const Shape& s) {
  Tensor magnitude = rand_uniform(s, 0.2, 1.2, g, f64);
  Tensor sign = add_scalar(mul_scalar(rand_bernoulli(s, 0.5, g, f64), 2.0), -1.0);
  return mul(magnitude, sign);
}

const std::vector<OpCase>& op_table() {
  static const std::vector<OpCase> table = [] {
    std::vector<OpCase> t;
    for (auto cases : {elementwise_op_cases, reduce_op_cases, linalg_op_cases, shape_op_cases, conv_op_cases}) {
      std::vector<OpCase> c = cases();
      t.insert(t.end(), std::make_move_iterator(c.begin()), std::make_move_iterator(c.end()));
    }
    return t;
  }();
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
