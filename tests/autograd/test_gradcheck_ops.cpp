// Every op in the registry, at every order it claims, against finite differences.
#include <gtest/gtest.h>

#include <set>

#include "autograd/op_table.h"

namespace mograd {
namespace {

struct OpOrder {
  const OpCase* op;
  int order;
};

std::vector<OpOrder> all_checks() {
  std::vector<OpOrder> v;
  for (const OpCase& op : op_table())
    for (int order = 1; order <= op.max_order; ++order) v.push_back({&op, order});
  return v;
}

class RegisteredOp : public ::testing::TestWithParam<OpOrder> {};

TEST_P(RegisteredOp, GradientMatchesFiniteDifferences) {
  const OpOrder& p = GetParam();
  for (std::uint64_t seed : {1, 2, 3}) {
    GradcheckResult r = check_op(*p.op, p.order, seed);
    EXPECT_TRUE(r.pass) << p.op->name << " order " << p.order << " seed " << seed << ": " << r.detail;
  }
}

INSTANTIATE_TEST_SUITE_P(OpTable, RegisteredOp, ::testing::ValuesIn(all_checks()),
                         [](const ::testing::TestParamInfo<OpOrder>& info) {
                           return info.param.op->name + "_order" + std::to_string(info.param.order);
                         });

TEST(OpTable, CoversTheFoundationOps) {
  int first = 0, second = 0;
  std::set<std::string> names;
  for (const OpCase& op : op_table()) {
    EXPECT_TRUE(names.insert(op.name).second) << "registered twice: " << op.name;
    first += op.max_order >= 1;
    second += op.max_order >= 2;
  }
  EXPECT_GE(first, 25);
  EXPECT_GE(second, 20);
  for (const char* required : {"add", "sub", "mul", "div", "neg", "pow", "exp", "log", "sqrt", "abs", "sigmoid", "tanh", "relu",
                               "leaky_relu", "elu", "matmul", "sum", "mean", "reshape", "transpose", "concat", "slice", "clamp",
                               "where", "conv1d"}) {
    const OpCase* op = find_op(op_table(), required);
    ASSERT_NE(op, nullptr) << required;
    EXPECT_EQ(op->max_order, 2) << required;
  }
}

}  // namespace
}  // namespace mograd
