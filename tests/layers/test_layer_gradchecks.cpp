// Every layer case registered beside the op table, at every order it claims.
#include <gtest/gtest.h>

#include "layers/op_cases.h"

namespace mograd {
namespace {

struct LayerCheck {
  const OpCase* op;
  int order;
};

std::vector<LayerCheck> layer_checks() {
  std::vector<LayerCheck> v;
  const std::size_t first_layer_case = op_table().size();  // all_op_cases() starts with the op table
  const std::vector<OpCase>& all = all_op_cases();
  for (std::size_t i = first_layer_case; i < all.size(); ++i)
    for (int order = 1; order <= all[i].max_order; ++order) v.push_back({&all[i], order});
  return v;
}

class RegisteredLayer : public ::testing::TestWithParam<LayerCheck> {};

TEST_P(RegisteredLayer, GradientMatchesFiniteDifferences) {
  const LayerCheck& p = GetParam();
  for (std::uint64_t seed : {1, 2}) {
    GradcheckResult r = check_op(*p.op, p.order, seed);
    EXPECT_TRUE(r.pass) << p.op->name << " order " << p.order << " seed " << seed << ": " << r.detail;
  }
}

INSTANTIATE_TEST_SUITE_P(LayerCases, RegisteredLayer, ::testing::ValuesIn(layer_checks()),
                         [](const ::testing::TestParamInfo<LayerCheck>& info) {
                           return info.param.op->name + "_order" + std::to_string(info.param.order);
                         });

TEST(LayerCases, NamesAreUniqueAcrossTheWholeRegistry) {
  std::set<std::string> names;
  for (const OpCase& op : all_op_cases()) EXPECT_TRUE(names.insert(op.name).second) << "registered twice: " << op.name;
}

}  // namespace
}  // namespace mograd
