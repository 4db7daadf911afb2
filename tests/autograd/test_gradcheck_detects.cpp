// The checkers themselves: a wrong first derivative must fail gradcheck, a first
// derivative that is right but cut from the graph (so its own derivative is lost) must pass
// gradcheck and fail gradgradcheck, and a NaN or infinity on either side fails both.
#include <gtest/gtest.h>

#include <cmath>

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

// x + sqrt(x − x): the value is x, the numerical derivative 1, the analytical one NaN
// (0.5 / sqrt(0) · 0); and log(x − 0.5) at x = 0.5 + ε/2, finite analytically, whose
// numerical derivative reads log of a negative number. Both must fail, at both orders, the
// first with an infinite error rather than a NaN that compares false with everything.
TEST(Gradcheck, RejectsNaNAndInfinityOnEitherSide) {
  const VarFunction nan_analytical = [](const std::vector<Var>& a) { return a[0] + sqrt(a[0] - a[0]); };
  const VarFunction nan_numerical = [](const std::vector<Var>& a) { return log(a[0] - 0.5); };
  const GradcheckOptions opt;
  const Tensor at_edge = Tensor::from({0.5 + opt.eps / 2, 2.0}, {2}, Dtype::f64);
  Generator gen(3);
  for (const auto& [f, x] : {std::pair{nan_analytical, sample()}, std::pair{nan_numerical, at_edge}}) {
    const GradcheckResult first = gradcheck(f, {x});
    EXPECT_FALSE(first.pass) << first.detail;
    EXPECT_TRUE(std::isinf(first.max_abs_err)) << first.max_abs_err;
    EXPECT_NE(first.detail.find("nan"), std::string::npos) << first.detail;
    // The second order sees the same point through the first derivative (NaN, or a
    // difference quotient across the pole): it fails too, whichever way.
    const GradcheckResult second = gradgradcheck(f, {x}, gen);
    EXPECT_FALSE(second.pass) << second.detail;
  }
}

TEST(Gradcheck, RequiresFloat64) {
  EXPECT_THROW(gradcheck([](const std::vector<Var>& a) { return a[0]; }, {Tensor::ones({2})}), Error);
}

}  // namespace
}  // namespace mograd
