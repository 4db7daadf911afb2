// Every recorded op is gradient-checked, by construction: each name that autograd/ and
// layers/ pass to record() or record_first_order() must appear as a node in the graph of at
// least one registered case, and a case may claim less than order 2 only when its graph holds
// a first-order-only node (the engine refuses a second order through those) or it says why
// (OpCase::first_order_because). A new op with no case, or a case that under-claims, fails here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "autograd/node.h"
#include "layers/op_cases.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

// The names the sources record, from their `record("name"` and `record_first_order("name"`
// calls. The engine's own "first_order_only" wrapper is not an op.
std::set<std::string> recorded_names() {
  std::set<std::string> names;
  const std::regex call(R"(record(_first_order)?\(\"([a-z0-9_]+)\")");
  for (const char* dir : {"autograd", "layers"})
    for (const fs::directory_entry& e : fs::directory_iterator(fs::path(MOGRAD_SOURCE_DIR) / dir)) {
      if (e.path().extension() != ".cpp") continue;
      std::ifstream in(e.path());
      std::stringstream text;
      text << in.rdbuf();
      const std::string s = text.str();
      for (auto it = std::sregex_iterator(s.begin(), s.end(), call); it != std::sregex_iterator(); ++it)
        names.insert((*it)[2].str());
    }
  names.erase("first_order_only");
  return names;
}

struct GraphNodes {
  std::set<std::string> names;
  bool has_first_order_only = false;
};

// The nodes of the graph a case's function records, walked from its output.
GraphNodes nodes_of(const OpCase& op) {
  Generator gen(1);
  std::vector<Var> inputs;
  for (Tensor& t : op.inputs(gen)) inputs.emplace_back(std::move(t), true);
  const Var out = op.fn(inputs);
  GraphNodes g;
  std::vector<const Node*> stack;
  std::set<const Node*> seen;
  if (out.grad_fn()) stack.push_back(out.grad_fn().get());
  while (!stack.empty()) {
    const Node* n = stack.back();
    stack.pop_back();
    if (!seen.insert(n).second) continue;
    g.names.insert(n->name());
    g.has_first_order_only = g.has_first_order_only || !n->higher_order();
    for (const Var& v : n->inputs())
      if (v.defined() && v.grad_fn()) stack.push_back(v.grad_fn().get());
  }
  return g;
}

TEST(OpCoverage, EveryRecordedOpIsInTheGraphOfSomeCase) {
  const std::set<std::string> recorded = recorded_names();
  ASSERT_GT(recorded.size(), 30u) << "the source scan found too few record() calls: is MOGRAD_SOURCE_DIR right?";
  std::set<std::string> covered;
  for (const OpCase& op : all_op_cases()) {
    const GraphNodes g = nodes_of(op);
    covered.insert(g.names.begin(), g.names.end());
  }
  for (const std::string& name : recorded)
    EXPECT_TRUE(covered.count(name)) << "'" << name << "' is recorded but no case of all_op_cases() runs it";
}

TEST(OpCoverage, ACaseClaimsOrderTwoUnlessItsGraphIsFirstOrderOnly) {
  for (const OpCase& op : all_op_cases()) {
    const GraphNodes g = nodes_of(op);
    if (op.max_order < 2)
      EXPECT_TRUE(g.has_first_order_only || !op.first_order_because.empty())
          << op.name << " claims order " << op.max_order
          << " but every node of its graph has a differentiable backward, and it gives no reason";
    else
      EXPECT_FALSE(g.has_first_order_only) << op.name << " claims order 2 through a first-order-only node";
  }
}

}  // namespace
}  // namespace mograd
