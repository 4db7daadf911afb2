#pragma once
// Finite-difference checks of the recorded gradients, in float64.
//
// gradcheck compares the whole Jacobian of f: one backward pass per output element
// (analytical rows) against central differences (f(x + eps) − f(x − eps)) / 2eps, one
// input element at a time (numerical columns). gradgradcheck runs gradcheck on the
// function (x, v) -> ∂<f(x), v>/∂x built with create_graph, which checks the backward of
// the backward, including its dependence on the incoming gradient v.
#include <functional>
#include <string>
#include <vector>

#include "autograd/var.h"
#include "tensor/random.h"

namespace mograd {

struct GradcheckOptions {
  double eps = 1e-6;
  double atol = 1e-5;
  double rtol = 1e-3;
};

struct GradcheckResult {
  double max_abs_err = 0.0;
  double max_rel_err = 0.0;  // |analytical − numerical| / max(|analytical|, |numerical|), over entries above atol
  bool pass = true;
  std::string detail;  // where the worst mismatch was, when it failed
};

using VarFunction = std::function<Var(const std::vector<Var>&)>;

// Inputs must be float64; every input is differentiated.
GradcheckResult gradcheck(const VarFunction& f, const std::vector<Tensor>& inputs, const GradcheckOptions& options = {});
GradcheckResult gradgradcheck(const VarFunction& f, const std::vector<Tensor>& inputs, Generator& gen,
                              const GradcheckOptions& options = {});

}  // namespace mograd
