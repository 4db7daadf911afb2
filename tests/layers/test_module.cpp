// Module: names, modes, freezing, state dicts; Linear and its initialisation.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/linear.h"
#include "tensor/ops_elementwise.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

// Two Linears under one parent, with a buffer.
class TwoLayer : public Module {
 public:
  explicit TwoLayer(Generator& g)
      : first(register_module("first", std::make_shared<Linear>(3, 4, g))),
        second(register_module("second", std::make_shared<Linear>(4, 2, g, LinearOptions{.bias = false}))),
        counter(register_buffer("counter", Tensor::zeros({1}))) {}
  std::string describe() const override { return "TwoLayer"; }
  Var forward(const Var& x) { return second->forward(tanh(first->forward(x))); }

  std::shared_ptr<Linear> first, second;
  Tensor& counter;
};

TEST(Module, NamesAreHierarchicalInRegistrationOrder) {
  Generator g(1);
  TwoLayer m(g);
  std::vector<std::string> names;
  for (auto& [n, p] : m.named_parameters()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"first.weight", "first.bias", "second.weight"}));
  EXPECT_EQ(m.parameter_count(), 3 * 4 + 4 + 4 * 2);
  EXPECT_EQ(m.named_buffers().size(), 1u);
  EXPECT_NE(m.summary().find("second: Linear(4 -> 2, no bias)  (8 parameters)"), std::string::npos) << m.summary();
}

TEST(Module, TrainAndEvalReachEveryChild) {
  Generator g(1);
  TwoLayer m(g);
  EXPECT_TRUE(m.first->is_training());
  m.eval();
  EXPECT_FALSE(m.first->is_training());
  EXPECT_FALSE(m.second->is_training());
  m.train();
  EXPECT_TRUE(m.second->is_training());
}

TEST(Module, FreezingStopsGradientsOfThatSubModuleOnly) {
  Generator g(1);
  TwoLayer m(g);
  m.first->requires_grad(false);
  Var x(rand_normal({5, 3}, 0, 1, g));
  backward(sum(m.forward(x)));
  EXPECT_FALSE(m.first->weight().grad().defined());
  EXPECT_TRUE(m.second->weight().grad().defined());
}

TEST(Module, StateDictRoundTripsAndRejectsMismatches) {
  Generator g1(1), g2(2);
  TwoLayer a(g1), b(g2);
  fill_(a.counter, 7.0);
  b.load_state_dict(a.state_dict());
  EXPECT_EQ(b.first->weight().value().to_vector(), a.first->weight().value().to_vector());
  EXPECT_EQ(b.counter.item(), 7.0);
  StateDict wrong = a.state_dict();
  wrong["first.bias"] = Tensor::zeros({5});
  std::string msg = error_of([&] { b.load_state_dict(wrong); });
  EXPECT_NE(msg.find("first.bias"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[5]"), std::string::npos) << msg;
  StateDict missing = a.state_dict();
  missing.erase("second.weight");
  EXPECT_NE(error_of([&] { b.load_state_dict(missing); }).find("second.weight"), std::string::npos);
}

TEST(Module, AliasedReplicaSharesTheStateButKeepsItsOwnGradients) {
  Generator g1(1), g2(2);
  TwoLayer model(g1), replica(g2);
  replica.alias_state_of(model);
  EXPECT_TRUE(replica.first->weight().value().shares_storage(model.first->weight().value()));
  EXPECT_TRUE(replica.counter.shares_storage(model.counter));
  fill_(model.counter, 3.0);  // an update of the model (an optimizer step) is seen by the replica
  EXPECT_EQ(replica.counter.item(), 3.0);

  Var x(rand_normal({5, 3}, 0, 1, g1));
  backward(sum(replica.forward(x)));
  EXPECT_TRUE(replica.first->weight().grad().defined());
  EXPECT_FALSE(model.first->weight().grad().defined());
  backward(sum(model.forward(x)));
  EXPECT_EQ(model.first->weight().grad().value().to_vector(), replica.first->weight().grad().value().to_vector());

  Linear other(3, 4, g1);
  EXPECT_NE(error_of([&] { other.alias_state_of(*model.second); }).find("alias_state_of"), std::string::npos);
  Linear narrow(3, 5, g1);
  EXPECT_NE(error_of([&] { narrow.alias_state_of(*model.first); }).find("weight"), std::string::npos);
}

TEST(Linear, InitialisesLikePyTorch) {
  Generator g(3);
  Linear big(400, 300, g);
  double bound = 1.0 / std::sqrt(400.0);
  double max_w = 0, sum_sq = 0;
  std::vector<double> w = big.weight().value().to_vector();
  for (double v : w) {
    max_w = std::max(max_w, std::abs(v));
    sum_sq += v * v;
  }
  EXPECT_LE(max_w, bound);
  EXPECT_GT(max_w, 0.99 * bound);
  // U(−b, b) has variance b²/3.
  EXPECT_NEAR(sum_sq / static_cast<double>(w.size()), bound * bound / 3.0, 0.02 * bound * bound);
  Generator same(3);
  EXPECT_EQ(Linear(400, 300, same).weight().value().to_vector(), w);
}

TEST(Linear, AppliesOverTheLastAxis) {
  Generator g(4);
  Linear l(3, 2, g, {.dtype = Dtype::f64});
  Var x(rand_normal({2, 5, 3}, 0, 1, g, Dtype::f64));
  Var y = l.forward(x);
  ASSERT_EQ(y.shape(), (Shape{2, 5, 2}));
  double want = l.bias()->value().at({1});
  for (int i = 0; i < 3; ++i) want += x.value().at({1, 4, i}) * l.weight().value().at({i, 1});
  EXPECT_NEAR(y.value().at({1, 4, 1}), want, 1e-12);
  std::string msg = error_of([&] { l.forward(Var(Tensor::zeros({2, 4}, Dtype::f64))); });
  EXPECT_NE(msg.find("[Linear]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 4]"), std::string::npos) << msg;
}

}  // namespace
}  // namespace mograd
