// The engine: accumulation, grad(), modes, graph release, long graphs, errors.
#include <gtest/gtest.h>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_elementwise.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

Var leaf(std::initializer_list<double> v, Shape s) { return Var(Tensor::from(v, s, Dtype::f64), true); }

TEST(Backward, SumsTheGradientsOfAVarUsedTwice) {
  Var x = leaf({1.0, -2.0, 3.0}, {3});
  Var y = sum(x * x + x);  // d/dx = 2x + 1
  backward(y);
  EXPECT_EQ(x.grad().value().to_vector(), (std::vector<double>{3.0, -3.0, 7.0}));
}

TEST(Backward, AccumulatesAcrossCallsUntilZeroGrad) {
  Var x = leaf({2.0}, {1});
  backward(sum(x * 3.0));
  backward(sum(x * 3.0));
  EXPECT_DOUBLE_EQ(x.grad().value().item(), 6.0);
  x.zero_grad();
  EXPECT_FALSE(x.grad().defined());
  backward(sum(x * x));
  EXPECT_DOUBLE_EQ(x.grad().value().item(), 4.0);
}

// Gradients are summed in place where no one else can see the buffer; a gradient someone
// kept a handle on, or a tensor shared by two gradients, must not change under them.
TEST(Backward, AccumulatingNeverChangesATensorSomeoneElseHolds) {
  Var x = leaf({1.0, 2.0}, {2});
  backward(sum(x * 3.0));
  const Var kept = x.grad();
  const Tensor kept_value = kept.value();
  backward(sum(x * 2.0));
  EXPECT_EQ(kept_value.to_vector(), (std::vector<double>{3.0, 3.0}));
  EXPECT_EQ(x.grad().value().to_vector(), (std::vector<double>{5.0, 5.0}));

  Var a = leaf({1.0}, {1}), b = leaf({1.0}, {1});
  Var y = sum(a + b);  // add's backward hands both inputs the same incoming gradient
  backward(y * 1.0, Var(), {.retain_graph = true});
  backward(y * 4.0);
  EXPECT_DOUBLE_EQ(a.grad().value().item(), 5.0);
  EXPECT_DOUBLE_EQ(b.grad().value().item(), 5.0);
}

TEST(AccumulateGrad, AddsIntoALeafAndChecksTheShape) {
  Var x = leaf({1.0, 2.0}, {2});
  x.accumulate_grad(Tensor::from({0.5, 0.25}, {2}, Dtype::f64));
  x.accumulate_grad(Tensor::from({0.5, 0.25}, {2}, Dtype::f64));
  EXPECT_EQ(x.grad().value().to_vector(), (std::vector<double>{1.0, 0.5}));
  EXPECT_NE(error_of([&] { x.accumulate_grad(Tensor::from({1.0}, {1}, Dtype::f64)); }).find("[var] accumulate_grad"),
            std::string::npos);
  EXPECT_NE(error_of([&] { (x * 2.0).accumulate_grad(Tensor::from({1.0, 1.0}, {2}, Dtype::f64)); }).find("not a leaf"),
            std::string::npos);
}

TEST(Backward, BroadcastGradientsSumBackToTheOperandShape) {
  Var a = leaf({1, 2, 3, 4, 5, 6}, {2, 3});
  Var b = leaf({10, 20, 30}, {3});
  backward(sum(a * b));
  EXPECT_EQ(b.grad().value().to_vector(), (std::vector<double>{5, 7, 9}));
  EXPECT_EQ(a.grad().value().to_vector(), (std::vector<double>{10, 20, 30, 10, 20, 30}));
}

TEST(Backward, NonScalarOutputNeedsAGradOutput) {
  Var x = leaf({1, 2}, {2});
  Var y = x * 2.0;
  std::string msg = error_of([&] { backward(y); });
  EXPECT_NE(msg.find("not a scalar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2]"), std::string::npos) << msg;
  backward(y, Var(Tensor::from({1.0, -1.0}, {2}, Dtype::f64)));
  EXPECT_EQ(x.grad().value().to_vector(), (std::vector<double>{2.0, -2.0}));
}

TEST(Backward, ReleasesTheGraphUnlessRetained) {
  Var x = leaf({1.0}, {1});
  Var y = sum(exp(x));
  backward(y, Var(), {.retain_graph = true});
  backward(y);  // the retained graph runs again
  EXPECT_NEAR(x.grad().value().item(), 2.0 * std::exp(1.0), 1e-12);
  std::string msg = error_of([&] { backward(y); });
  EXPECT_NE(msg.find("already released"), std::string::npos) << msg;
}

TEST(NoGrad, RecordsNothing) {
  Var x = leaf({1.0, 2.0}, {2});
  Var y;
  {
    NoGradGuard guard;
    y = x * x;
  }
  EXPECT_FALSE(y.requires_grad());
  EXPECT_EQ(y.grad_fn(), nullptr);
  Var z = x * x;
  EXPECT_TRUE(z.requires_grad());
  ASSERT_NE(z.grad_fn(), nullptr);
  EXPECT_STREQ(z.grad_fn()->name(), "mul");
}

TEST(Detach, CutsTheGraphAndSharesTheValue) {
  Var x = leaf({3.0}, {1});
  Var y = x * x;
  Var d = y.detach();
  EXPECT_FALSE(d.requires_grad());
  EXPECT_TRUE(d.value().shares_storage(y.value()));
  backward(sum(x * d));  // d is a constant 9
  EXPECT_DOUBLE_EQ(x.grad().value().item(), 9.0);
}

TEST(Grad, ReturnsGradientsOfIntermediatesWithoutTouchingDotGrad) {
  Var x = leaf({1.0, 2.0}, {2});
  Var h = x * 3.0;
  Var y = sum(h * h);
  std::vector<Var> g = grad({y}, {h, x});
  EXPECT_EQ(g[0].value().to_vector(), (std::vector<double>{6.0, 12.0}));   // 2h
  EXPECT_EQ(g[1].value().to_vector(), (std::vector<double>{18.0, 36.0}));  // 18x
  EXPECT_FALSE(x.grad().defined());
}

TEST(Grad, UnusedInputsAreAnErrorUnlessAllowed) {
  Var x = leaf({1.0}, {1}), unused = leaf({1.0}, {1});
  Var y = sum(x * 2.0);
  std::string msg = error_of([&] { grad({y}, {unused}, {}, {.retain_graph = true}); });
  EXPECT_NE(msg.find("not used"), std::string::npos) << msg;
  std::vector<Var> g = grad({y}, {x, unused}, {}, {.allow_unused = true});
  EXPECT_DOUBLE_EQ(g[0].value().item(), 2.0);
  EXPECT_FALSE(g[1].defined());
}

TEST(Grad, SecondDerivativeThroughCreateGraph) {
  Var x = leaf({0.3, -0.7}, {2});
  Var y = sum(tanh(x));
  Var g = grad({y}, {x}, {}, {.create_graph = true})[0];  // 1 - tanh²
  ASSERT_TRUE(g.requires_grad());
  Var gg = grad({sum(g)}, {x})[0];  // -2 tanh (1 - tanh²)
  for (int i = 0; i < 2; ++i) {
    double t = std::tanh(x.value().at({i}));
    EXPECT_NEAR(gg.value().at({i}), -2.0 * t * (1.0 - t * t), 1e-12);
  }
}

TEST(Graph, LongChainsNeitherOverflowTheStackInBackwardNorInDestruction) {
  Var x = leaf({1.0}, {1});
  Var y = x;
  for (int i = 0; i < 200000; ++i) y = y * 1.0 + 0.0;
  backward(sum(y), Var(), {.retain_graph = true});
  EXPECT_DOUBLE_EQ(x.grad().value().item(), 1.0);
  y = Var();  // destroys 400 000 nodes
  SUCCEED();
}

TEST(Errors, ShapeMismatchNamesTheOpAndBothShapes) {
  Var a = leaf({1, 2, 3, 4, 5, 6}, {2, 3});
  Var b = leaf({1, 2, 3, 4}, {4});
  std::string msg = error_of([&] { a + b; });
  EXPECT_NE(msg.find("[add]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 3]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[4]"), std::string::npos) << msg;
  msg = error_of([&] { matmul(a, a); });
  EXPECT_NE(msg.find("[matmul]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[2, 3]"), std::string::npos) << msg;
}

// A fused op with a hand-written tensor backward: first order only.
Var fused_square(const Var& x) {
  return record_first_order("fused_square", square(x.value()), {x}, [](const GradContext& c) {
    return std::vector<Tensor>{mul(c.grad.value(), mul_scalar(c.inputs[0].value(), 2.0))};
  });
}

TEST(FirstOrderOnly, GivesTheGradient) {
  Var x = leaf({1.5, -2.0}, {2});
  backward(sum(fused_square(x)));
  EXPECT_EQ(x.grad().value().to_vector(), (std::vector<double>{3.0, -4.0}));
}

TEST(FirstOrderOnly, SecondOrderRaisesAnErrorNamingTheOp) {
  Var x = leaf({1.5, -2.0}, {2});
  Var g = grad({sum(fused_square(x))}, {x}, {}, {.create_graph = true})[0];  // fine so far
  EXPECT_EQ(g.value().to_vector(), (std::vector<double>{3.0, -4.0}));
  std::string msg = error_of([&] { grad({sum(g)}, {x}); });
  EXPECT_NE(msg.find("fused_square"), std::string::npos) << msg;
  EXPECT_NE(msg.find("first-order"), std::string::npos) << msg;
}

TEST(Leaves, OnlyLeavesCanBeMarked) {
  Var x = leaf({1.0}, {1});
  Var y = x * 2.0;
  EXPECT_THROW(y.set_requires_grad(false), Error);
  Var c(Tensor::ones({1}, Dtype::f64));
  EXPECT_FALSE(c.requires_grad());
  EXPECT_THROW(backward(sum(c)), Error);
}

}  // namespace
}  // namespace mograd
