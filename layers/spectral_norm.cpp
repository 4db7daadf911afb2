#include "layers/spectral_norm.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

#include "autograd/ops.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

std::vector<int> reversed_axes(int rank) {
  std::vector<int> perm(static_cast<std::size_t>(rank));
  std::iota(perm.rbegin(), perm.rend(), 0);
  return perm;
}

std::int64_t out_features(const Tensor& weight) { return weight.shape()[weight.rank() - 1]; }

// a / max(‖a‖, eps), in place.
void normalize_(Tensor& a, double eps) {
  double sq = 0.0;
  for (double x : a.to_vector()) sq += x * x;
  scale_(a, 1.0 / std::max(std::sqrt(sq), eps));
}

void check_vectors(const Tensor& weight, const Tensor& u, const Tensor& v, const char* op) {
  if (weight.rank() < 2) fail("[{}] expected a weight of rank 2 or more, got {}", op, weight.shape().str());
  const std::int64_t out = out_features(weight), rest = weight.numel() / out;
  if (!(u.shape() == Shape{out}) || !(v.shape() == Shape{rest}) || u.dtype() != weight.dtype() || v.dtype() != weight.dtype())
    fail("[{}] weight {} {} needs u [{}] and v [{}] of its dtype, got u {} {}, v {} {}", op, weight.shape().str(),
         dtype_name(weight.dtype()), out, rest, u.shape().str(), dtype_name(u.dtype()), v.shape().str(), dtype_name(v.dtype()));
}

}  // namespace

Tensor spectral_weight_matrix(const Tensor& weight) {
  const std::int64_t out = out_features(weight);
  return permute(weight, reversed_axes(weight.rank())).reshape({out, weight.numel() / out});
}

void power_iteration(const Tensor& weight, Tensor& u, Tensor& v, int iterations, double eps) {
  check_vectors(weight, u, v, "power_iteration");
  if (iterations < 1) return;
  NoGradGuard no_grad;
  const Tensor w = spectral_weight_matrix(weight);  // [out, rest]
  const std::int64_t out = w.shape()[0], rest = w.shape()[1];
  for (int i = 0; i < iterations; ++i) {
    Tensor nv = matmul(w, u.reshape({out, 1}), true, false).reshape({rest});  // Wᵀu
    normalize_(nv, eps);
    v.copy_from(nv);
    Tensor nu = matmul(w, v.reshape({rest, 1})).reshape({out});  // W v
    normalize_(nu, eps);
    u.copy_from(nu);
  }
}

Var spectral_sigma(const Var& weight, const Tensor& u, const Tensor& v) {
  check_vectors(weight.value(), u, v, "spectral_sigma");
  // σ = Σ W ⊙ (u vᵀ), with u vᵀ laid out as the weight itself: one product and one sum on
  // the graph, no transposed copy of W to differentiate, and ∂σ/∂W = u vᵀ (a constant).
  const std::int64_t out = u.numel(), rest = v.numel();
  Tensor outer = matmul(u.reshape({out, 1}), v.reshape({1, rest}));  // [out, rest]
  std::vector<std::int64_t> reversed_shape = weight.shape().vec();
  std::reverse(reversed_shape.begin(), reversed_shape.end());
  Tensor in_layout = permute(outer.reshape(std::span<const std::int64_t>(reversed_shape)), reversed_axes(weight.rank()));
  return reshape(sum(weight * Var(in_layout)), {1});
}

SpectralNorm::SpectralNorm(std::shared_ptr<Conv1D> layer, Generator& gen, SpectralNormOptions options)
    : conv_(std::move(layer)), options_(options) {
  if (!conv_) fail("[SpectralNorm] the wrapped Conv1D is null");
  register_module("layer", conv_);
  init_vectors(conv_->weight().value(), gen);
}

SpectralNorm::SpectralNorm(std::shared_ptr<Linear> layer, Generator& gen, SpectralNormOptions options)
    : linear_(std::move(layer)), options_(options) {
  if (!linear_) fail("[SpectralNorm] the wrapped Linear is null");
  register_module("layer", linear_);
  init_vectors(linear_->weight().value(), gen);
}

void SpectralNorm::init_vectors(const Tensor& weight, Generator& gen) {
  if (options_.iterations < 0) fail("[SpectralNorm] iterations must be >= 0, got {}", options_.iterations);
  const std::int64_t out = out_features(weight), rest = weight.numel() / out;
  Tensor u = rand_normal({out}, 0.0, 1.0, gen, weight.dtype());
  Tensor v = rand_normal({rest}, 0.0, 1.0, gen, weight.dtype());
  normalize_(u, options_.eps);
  normalize_(v, options_.eps);
  u_ = &register_buffer("u", u);
  v_ = &register_buffer("v", v);
}

Var& SpectralNorm::weight() { return conv_ ? conv_->weight() : linear_->weight(); }

Var* SpectralNorm::bias() { return conv_ ? conv_->bias() : linear_->bias(); }

Var SpectralNorm::normalized(const Var& weight) {
  if (is_training()) power_iteration(weight.value(), *u_, *v_, options_.iterations, options_.eps);
  // Copies: the next training forward pass updates the buffers in place.
  return weight / spectral_sigma(weight, u_->clone(), v_->clone());
}

Var SpectralNorm::normalized_weight() { return normalized(weight()); }

Var SpectralNorm::run_layer(const Var& x, const Var& weight, const Var& bias) const {
  if (conv_) return conv_->apply(x, weight, bias);
  // Linear's op (layers/linear.cpp) with the normalised weight.
  if (x.rank() < 1 || x.shape()[x.rank() - 1] != linear_->in_features())
    fail("[SpectralNorm] expected input [..., {}] for {}, got {}", linear_->in_features(), linear_->describe(), x.shape().str());
  if (bias.defined() && !(bias.shape() == Shape{linear_->out_features()}))
    fail("[SpectralNorm] expected bias [{}], got {}", linear_->out_features(), bias.shape().str());
  Var y = matmul(x, weight);
  return bias.defined() ? y + bias : y;
}

Var SpectralNorm::apply(const Var& x, const Var& weight, const Var& bias) {
  if (!(weight.shape() == this->weight().shape()))
    fail("[SpectralNorm] expected a weight {}, got {}", this->weight().shape().str(), weight.shape().str());
  return run_layer(x, normalized(weight), bias);
}

Var SpectralNorm::forward(const Var& x) {
  Var* b = bias();
  return apply(x, weight(), b ? *b : Var());
}

double SpectralNorm::sigma() const {
  NoGradGuard no_grad;
  const Var& w = conv_ ? conv_->weight() : linear_->weight();
  return spectral_sigma(w, *u_, *v_).item();
}

std::string SpectralNorm::describe() const {
  return fmt::format("SpectralNorm({} power iteration{} per training step)", options_.iterations, options_.iterations == 1 ? "" : "s");
}

}  // namespace mograd
