#include "train/models/control_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "tensor/error.h"

namespace mograd {

namespace {

// The Gauss-Newton step H·Δ = g (g: the descent direction) from weights `w` in [0, 1], a
// projected Newton step (Bertsekas 1982): a weight at a bound that the descent direction
// pushes past it stays there, and the step is solved over the others; then a weight at a
// bound that the step itself would push past it is held too and the step solved again
// (clamping after the solve would leave the others moved as if the bound had given way),
// one at a time, the furthest pushed first: another may only have been pushed out by it.
// Each solve is over the free weights alone: most of a face's weights rest at 0.
Eigen::VectorXd bounded_step(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& w) {
  const Eigen::Index C = w.size();
  auto pushed_out = [&w](Eigen::Index c, double direction) {
    return (w[c] <= 0.0 && direction < 0) || (w[c] >= 1.0 && direction > 0);
  };
  std::vector<Eigen::Index> free;
  for (Eigen::Index c = 0; c < C; ++c)
    if (!pushed_out(c, g[c])) free.push_back(c);
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(C);
  while (!free.empty()) {
    const auto F = static_cast<Eigen::Index>(free.size());
    Eigen::MatrixXd Hf(F, F);
    Eigen::VectorXd gf(F);
    for (Eigen::Index i = 0; i < F; ++i) {
      gf[i] = g[free[i]];
      for (Eigen::Index j = 0; j < F; ++j) Hf(i, j) = H(free[i], free[j]);
    }
    const Eigen::VectorXd step = Hf.ldlt().solve(gf);
    Eigen::Index worst = -1;
    for (Eigen::Index i = 0; i < F; ++i)
      if (pushed_out(free[i], step[i]) && (worst < 0 || std::abs(step[i]) > std::abs(step[worst]))) worst = i;
    if (worst < 0) {
      delta.setZero();
      for (Eigen::Index i = 0; i < F; ++i) delta[free[i]] = step[i];
      break;
    }
    free.erase(free.begin() + worst);
  }
  return delta;
}

}  // namespace

Tensor fit_controls(const EditingLayout& layout, const Tensor& weights, const Tensor& before, const Tensor& targets,
                    const std::vector<bool>& frames) {
  const std::int64_t T = weights.size(0), C = weights.size(1), D = targets.size(1);
  if (targets.size(0) != T || static_cast<std::int64_t>(frames.size()) != T || D != layout.rig_distances.num_distances() ||
      before.shape() != targets.shape())
    fail("[edit] fit_controls: weights [{}, {}], targets {}, {} frame flags, a map of {} distances", T, C,
         targets.shape().str(), frames.size(), layout.rig_distances.num_distances());
  std::vector<std::int64_t> controls;
  for (const GroupLayout& g : layout.groups) controls.insert(controls.end(), g.controls.begin(), g.controls.end());
  std::sort(controls.begin(), controls.end());
  controls.erase(std::unique(controls.begin(), controls.end()), controls.end());
  const auto K = static_cast<Eigen::Index>(controls.size());
  Tensor out = weights.clone();
  float* y = out.data<float>();
  const float* x = weights.data<float>();
  const float* target = targets.data<float>();
  const float* input = before.data<float>();
  for (std::int64_t t = 0; t < T; ++t) {
    if (!frames[t]) continue;
    Eigen::VectorXd w(C), model(C);
    for (std::int64_t c = 0; c < C; ++c) w[c] = model[c] = x[t * C + c];
    for (int step = 0; step < kControlFitSteps; ++step) {
      Tensor pose = Tensor::empty({C}, Dtype::f32);
      for (std::int64_t c = 0; c < C; ++c) pose.data<float>()[c] = static_cast<float>(w[c]);
      const DistanceCoefficients lin = layout.rig_distances.linearisation_at(pose);
      const float* d0 = lin.d0.data<float>();
      const float* a = lin.a.data<float>();  // [C, D]
      Eigen::MatrixXd J(K, C);
      Eigen::VectorXd r(K);
      for (Eigen::Index k = 0; k < K; ++k) {
        const std::int64_t d = controls[static_cast<std::size_t>(k)];
        const double weight = target[t * D + d] != input[t * D + d] ? std::sqrt(kEditedControlWeight) : 1.0;
        r[k] = weight * (target[t * D + d] - d0[d]);
        for (std::int64_t c = 0; c < C; ++c) J(k, c) = weight * a[c * D + d];
      }
      const Eigen::MatrixXd H = J.transpose() * J + kControlFitDamping * Eigen::MatrixXd::Identity(C, C);
      const Eigen::VectorXd g = J.transpose() * r - kControlFitDamping * (w - model);
      const Eigen::VectorXd delta = bounded_step(H, g, w);
      w = (w + delta).cwiseMax(0.0).cwiseMin(1.0);
    }
    for (std::int64_t c = 0; c < C; ++c) y[t * C + c] = static_cast<float>(w[c]);
  }
  return out;
}

}  // namespace mograd
