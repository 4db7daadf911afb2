#include "train/models/inpaint_loss.h"

#include <string>

#include "autograd/ops.h"
#include "layers/losses.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"
#include "train/models/inpaint_gan.h"
#include "train/models/marginal_loss.h"

namespace mograd {

const char* adversarial_form_name(AdversarialForm f) { return f == AdversarialForm::hinge ? "hinge" : "wgan"; }

AdversarialForm parse_adversarial_form(const std::string& name) {
  if (name == "hinge") return AdversarialForm::hinge;
  if (name == "wgan") return AdversarialForm::wgan;
  fail("[inpaint] unknown adversarial form '{}' (expected hinge or wgan)", name);
}

namespace {

// The truth with its padding at the neutral face.
Tensor real_part(const Tensor& truth, const Tensor& valid) { return valid.defined() ? mul(truth, valid) : truth; }

// The mean of per-element `x` [B, T, K] over the real frames (all when `valid` is undefined).
Var mean_over_real(const Var& x, const Tensor& valid) { return valid.defined() ? masked_mean(x, valid) : mean(x); }

}  // namespace

Var recompose(const Var& fill, const Tensor& truth, const Tensor& mask, const Tensor& valid) {
  const Tensor kept = mul(real_part(truth, valid), add_scalar(neg(mask), 1.0));
  return Var(kept) + fill * expand(Var(mask), fill.shape());
}

namespace {

void require_fill_shape(const Var& fill, const Tensor& truth) {
  if (!(fill.shape() == truth.shape()))
    fail("[inpaint loss] fill {} and truth {} differ in shape", fill.shape().str(), truth.shape().str());
}

Var adversarial_term(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                     const DistanceMap& loss_distances, const Tensor& valid) {
  return mean(1.0 - critic(critic_input(recompose(fill, truth, mask, valid), loss_distances)));
}

// L_feat's per-element errors [B, T, N]: α_gt where the animation was erased (1 where kept),
// or the thesis's other way round, times |G − X_gt| or its square.
Var weighted_errors(const Var& fill, const Tensor& truth, const Tensor& mask, const InpaintLossWeights& w) {
  const Tensor weight = w.alpha_on_kept ? add_scalar(mul_scalar(mask, 1.0 - w.alpha_gt), w.alpha_gt)
                                        : add_scalar(mul_scalar(mask, w.alpha_gt - 1.0), 1.0);
  const Var error = fill - Var(truth);
  return expand(Var(weight), fill.shape()) * (w.feat_squared ? square(error) : abs(error));
}

Var distance_term(const Var& fill, const Tensor& truth, const DistanceMap& loss_distances, const Tensor& valid) {
  return mean_over_real(square(loss_distances(fill) - Var(loss_distances(truth))), valid);
}

// Each window's mean of `errors` [B, T, N] over its real frames: [B, 1, 1].
Var window_means(const Var& errors, const Tensor& valid) {
  if (!valid.defined()) return mean(errors, {1, 2}, true);
  const Tensor count = mul_scalar(sum(valid, {1, 2}, true), static_cast<double>(errors.shape()[2]));  // [B, 1, 1]
  return sum(errors * expand(Var(valid), errors.shape()), {1, 2}, true) / Var(count);
}

// total += share · w_marg L_marg and marginal += share · L_marg, when w_marg is not 0.
void add_marginal(GeneratorLoss& l, const Var& fill, const Tensor& truth, const Tensor& mask,
                  const DistanceMap& loss_distances, const InpaintLossWeights& w, const Tensor& valid,
                  double share = 1.0) {
  if (w.marginal == 0) return;
  const Var marginal = marginal_loss(fill, truth, mask, loss_distances, valid);
  l.total = l.total + marginal * (w.marginal * share);
  l.marginal += share * marginal.value().item();
}

}  // namespace

GeneratorLoss generator_loss(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                             const DistanceMap& loss_distances, const InpaintLossWeights& w, const Tensor& valid) {
  require_fill_shape(fill, truth);
  GeneratorLoss l;
  const Var adversarial = adversarial_term(critic, fill, truth, mask, loss_distances, valid);
  const Var feat = mean_over_real(weighted_errors(fill, truth, mask, w), valid);
  const Var dis = distance_term(fill, truth, loss_distances, valid);
  l.total = adversarial * w.adversarial + feat * w.feat + dis * w.dis;
  add_marginal(l, fill, truth, mask, loss_distances, w, valid);
  l.adversarial = adversarial.value().item();
  l.feat = feat.value().item();
  l.dis = dis.value().item();
  return l;
}

GeneratorLoss generator_loss_of_draws(const Critic& critic, const std::vector<Var>& fills, const Tensor& truth,
                                      const Tensor& mask, const DistanceMap& loss_distances, const InpaintLossWeights& w,
                                      const Tensor& valid) {
  if (fills.empty()) fail("[inpaint loss] no fills");
  if (fills.size() == 1) return generator_loss(critic, fills[0], truth, mask, loss_distances, w, valid);
  GeneratorLoss l;
  Var adversarial, dis, nearest;  // the sums over the draws; each window's lowest L_feat
  const double k = static_cast<double>(fills.size());
  for (const Var& fill : fills) {
    require_fill_shape(fill, truth);
    const Var a = adversarial_term(critic, fill, truth, mask, loss_distances, valid);
    const Var d = distance_term(fill, truth, loss_distances, valid);
    const Var f = window_means(weighted_errors(fill, truth, mask, w), valid);
    adversarial = adversarial.defined() ? adversarial + a : a;
    dis = dis.defined() ? dis + d : d;
    nearest = nearest.defined() ? where(greater(nearest.value(), f.value()), f, nearest) : f;
  }
  const Var feat = mean(nearest);
  adversarial = adversarial * (1.0 / k);
  dis = dis * (1.0 / k);
  l.total = adversarial * w.adversarial + feat * w.feat + dis * w.dis;
  for (const Var& fill : fills) add_marginal(l, fill, truth, mask, loss_distances, w, valid, 1.0 / k);
  l.adversarial = adversarial.value().item();
  l.feat = feat.value().item();
  l.dis = dis.value().item();
  return l;
}

DiscriminatorLoss discriminator_loss(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                                     const DistanceMap& loss_distances, const InpaintLossWeights& w, Generator& gen,
                                     const Tensor& valid) {
  const Var y_gt = critic_input(Var(real_part(truth, valid)), loss_distances);
  const Var y_rec = critic_input(recompose(fill.detach(), truth, mask, valid), loss_distances);
  Var real = 1.0 - critic(y_gt), fake = 1.0 + critic(y_rec);
  if (w.form == AdversarialForm::hinge) {
    real = relu(real);
    fake = relu(fake);
  }
  const Var real_term = mean(real), fake_term = mean(fake);
  const Var gp = gradient_penalty(critic, interpolate_samples(y_gt, y_rec, gen), mask);
  DiscriminatorLoss l;
  l.total = real_term + fake_term + gp * w.gp;
  l.real = real_term.value().item();
  l.fake = fake_term.value().item();
  l.gp = gp.value().item();
  return l;
}

}  // namespace mograd
