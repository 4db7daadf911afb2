// The checkers themselves: a wrong first derivative must fail gradcheck, and a first
// derivative that is right but cut from the graph (so its own derivative is lost) must pass
// gradcheck and fail gradgradcheck.
#include <gtest/gtest.h>

#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_elementwise.h"

namespace mograd {
namespace {

// x³ with the derivative 2x² instead of 3x².
Var wrong_cube(const Var& x) {
  return record("wrong_cube", pow(x.value(), 3.0), {x},
                [](const GradContext& c) { return grads(c.grad * (2.0 * square(c.inputs[0]))); });
}

// x³ with the right derivative, computed as a constant: correct values, no second order.
Var detached_cube(const Var& x) {
  return record("detached_cube", pow(x.value(), 3.0), {x},
                [](const GradContext& c) { return grads(c.grad * Var(mul_scalar(square(c.inputs[0].value()), 3.0))); });
}

Tensor sample() { return Tensor::from({0.5, -1.25, 2.0}, {3}, Dtype::f64); }

TEST(Gradcheck, RejectsAWrongFirstDerivative) {
  GradcheckResult r = gradcheck([](const std::vector<Var>& a) { return wrong_cube(a[0]); }, {sample()});
  EXPECT_FALSE(r.pass);
  EXPECT_GT(r.max_abs_err, 0.1);
  EXPECT_NE(r.detail.find("analytical"), std::string::npos);
}

TEST(Gradcheck, AcceptsTheRightDerivative) {
  GradcheckResult r = gradcheck([](const std::vector<Var>& a) { return pow(a[0], 3.0); }, {sample()});
  EXPECT_TRUE(r.pass) << r.detail;
  EXPECT_LT(r.max_abs_err, 1e-6);
}

TEST(Gradgradcheck, RejectsAFirstDerivativeCutFromTheGraph) {
  Generator gen(7);
  VarFunction f = [](const std::vector<Var>& a) { return detached_cube(a[0]); };
  EXPECT_TRUE(gradcheck(f, {sample()}).pass);
  GradcheckResult r = gradgradcheck(f, {sample()}, gen);
  EXPECT_FALSE(r.pass);
}

TEST(Gradcheck, RequiresFloat64) {
  EXPECT_THROW(gradcheck([](const std::vector<Var>& a) { return a[0]; }, {Tensor::ones({2})}), Error);
}

}  // namespace
}  // namespace mograd
