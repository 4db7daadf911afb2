#pragma once
// The registry of differentiable ops: each op once, with a maker of float64 sample inputs
// (chosen away from kinks, where finite differences are meaningless) and the highest order
// its gradient supports. The tests and `mograd gradcheck` both check every entry.
#include <functional>
#include <string>
#include <vector>

#include "autograd/gradcheck.h"

namespace mograd {

struct OpCase {
  std::string name;
  int max_order;  // 1: gradient only; 2: gradient of the gradient too
  std::function<std::vector<Tensor>(Generator&)> inputs;
  VarFunction fn;
  // Why a case whose graph is differentiable to any order is checked at order 1 only (a case
  // through a first-order-only node needs no reason: the engine refuses order 2 there).
  std::string first_order_because = {};
};

// What the cases are written with: float64 samples, and the shapes of their functions.
namespace op_case {
using Inputs = std::vector<Tensor>;
using Args = const std::vector<Var>&;
inline constexpr Dtype f64 = Dtype::f64;
Tensor normal(Generator& g, const Shape& s, double stddev = 1.0);
Tensor positive(Generator& g, const Shape& s);  // in [0.5, 2]
Tensor off_zero(Generator& g, const Shape& s);  // |x| in [0.2, 1.2], either sign: clear of a kink at 0
}  // namespace op_case

const std::vector<OpCase>& op_table();
// Its parts: each ops file's cases, in a file beside it (autograd/ops_<name>_cases.cpp).
std::vector<OpCase> elementwise_op_cases();
std::vector<OpCase> reduce_op_cases();
std::vector<OpCase> linalg_op_cases();
std::vector<OpCase> shape_op_cases();
std::vector<OpCase> conv_op_cases();
const OpCase* find_op(const std::vector<OpCase>& table, const std::string& name);

// Checks one op at one order (1 or 2) with inputs drawn from a generator seeded by `seed`.
GradcheckResult check_op(const OpCase& op, int order, std::uint64_t seed = 1);

}  // namespace mograd
