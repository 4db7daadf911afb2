#include "autograd/gradcheck.h"

#include <cmath>
#include <limits>
#include <fmt/format.h>

#include "autograd/engine.h"
#include "autograd/ops.h"

namespace mograd {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::vector<Var> leaves(const std::vector<Tensor>& values) {
  std::vector<Var> vs;
  for (const Tensor& t : values) {
    if (t.dtype() != Dtype::f64) fail("[gradcheck] inputs must be float64, got {}", dtype_name(t.dtype()));
    vs.emplace_back(t.clone(), true);
  }
  return vs;
}

// f at `inputs` with input i's element j moved by delta, as doubles.
std::vector<double> evaluate_shifted(const VarFunction& f, const std::vector<Tensor>& inputs, std::size_t i, std::int64_t j,
                                     double delta) {
  std::vector<Tensor> shifted = inputs;
  shifted[i] = inputs[i].clone();
  shifted[i].data<double>()[j] += delta;
  // Inputs still require grad: f may itself differentiate (gradgradcheck's function does).
  return f(leaves(shifted)).value().to_vector();
}

}  // namespace

GradcheckResult gradcheck(const VarFunction& f, const std::vector<Tensor>& inputs, const GradcheckOptions& opt) {
  std::vector<Var> xs = leaves(inputs);
  Var y = f(xs);
  const std::int64_t ny = y.numel();

  // Analytical Jacobian, one row per output element.
  std::vector<std::vector<Tensor>> rows(static_cast<std::size_t>(ny));
  for (std::int64_t k = 0; k < ny; ++k) {
    Tensor onehot = Tensor::zeros(y.shape(), Dtype::f64);
    onehot.data<double>()[k] = 1.0;
    std::vector<Var> gs = grad({y}, xs, {Var(onehot)}, {.create_graph = false, .retain_graph = true, .allow_unused = true});
    for (std::size_t i = 0; i < xs.size(); ++i)
      rows[k].push_back(gs[i].defined() ? gs[i].value() : Tensor::zeros(xs[i].shape(), Dtype::f64));
  }

  GradcheckResult r;
  double worst = -1.0;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    for (std::int64_t j = 0; j < inputs[i].numel(); ++j) {
      std::vector<double> plus = evaluate_shifted(f, inputs, i, j, opt.eps);
      std::vector<double> minus = evaluate_shifted(f, inputs, i, j, -opt.eps);
      for (std::int64_t k = 0; k < ny; ++k) {
        double numerical = (plus[k] - minus[k]) / (2.0 * opt.eps);
        double analytical = rows[k][i].data<double>()[j];
        // A NaN or an infinity on either side fails, with an infinite error: compared as a
        // number, NaN would pass every `>` below and vanish from std::max.
        const bool finite = std::isfinite(analytical) && std::isfinite(numerical);
        const double err = finite ? std::abs(analytical - numerical) : kInfinity;
        const double scale = std::max(std::abs(analytical), std::abs(numerical));
        r.max_abs_err = std::max(r.max_abs_err, err);
        if (!finite) r.max_rel_err = kInfinity;
        else if (scale > opt.atol) r.max_rel_err = std::max(r.max_rel_err, err / scale);
        const bool ok = finite && err <= opt.atol + opt.rtol * std::abs(numerical);
        if (!ok && err > worst) {
          worst = err;
          r.pass = false;
          r.detail = fmt::format("input {} element {}, output element {}: analytical {:.8g}, numerical {:.8g}", i, j, k, analytical,
                                 numerical);
        }
      }
    }
  }
  return r;
}

GradcheckResult gradgradcheck(const VarFunction& f, const std::vector<Tensor>& inputs, Generator& gen,
                              const GradcheckOptions& opt) {
  Shape out_shape;
  {
    NoGradGuard no_grad;
    out_shape = f(leaves(inputs)).shape();
  }
  const std::size_t n = inputs.size();
  // (x..., v) -> the first-order gradients, flattened and concatenated.
  VarFunction first_order = [&f, n](const std::vector<Var>& args) {
    std::vector<Var> xs(args.begin(), args.begin() + static_cast<std::ptrdiff_t>(n));
    Var y = f(xs);
    std::vector<Var> gs = grad({y}, xs, {args[n]}, {.create_graph = true, .retain_graph = true, .allow_unused = true});
    std::vector<Var> flat;
    for (std::size_t i = 0; i < n; ++i)
      flat.push_back(reshape(gs[i].defined() ? gs[i] : Var(Tensor::zeros(xs[i].shape(), Dtype::f64)), {-1}));
    return concat(flat, 0);
  };
  std::vector<Tensor> args = inputs;
  args.push_back(rand_normal(out_shape, 0.0, 1.0, gen, Dtype::f64));
  return gradcheck(first_order, args, opt);
}

}  // namespace mograd
