#pragma once
// The chapter 6 losses (seed eq. 6.1–6.3, THESIS.md Model 3), with
//   X_rec = (1 − M) ⊙ X_gt + M ⊙ G(X_i),   Y = X ⊕ X·A (critic_input, the 6 loss distances)
//
//   L_feat = mean(α_gt (1 − M) ⊙ |G − X_gt| + M ⊙ |G − X_gt|)                       (6.1)
//   L_dis  = mean((G·A − X_gt·A)²)   eq. 4.8's first term: ch. 6 has no tracker input whose
//                                    distances the second term (α_dis ‖D_i − D̂‖²) would use
//   L_G    = E[1 − D(Y_rec)] + w_feat L_feat + w_dis L_dis                          (6.2)
//   L_D    = E[1 − D(Y_gt)] + E[1 + D(Y_rec)] + w_gp L_gp                           (6.3)
//   L_gp   = E[(‖∇_U D(U) ⊙ M‖ − 1)²],  U = t Y_gt + (1 − t) Y_rec, t ~ U(0, 1) per sample
//
// The generator is scored on the recomposed sequence, the one the discriminator is shown.
// Adversarial form of L_D: `wgan` is (6.3) as written (a Wasserstein critic; the constants
// only shift the value); `hinge` (the default) clips each term at zero,
//   E[max(0, 1 − D(Y_gt))] + E[max(0, 1 + D(Y_rec))],
// the form of the inpainting papers the thesis follows (Yu et al. 2019, Jo & Park 2019),
// whose "1 −" and "1 +" only make sense with the clip. L_G's adversarial term is the same in
// both: those papers' generators minimise −E[D], which 1 − D(·) is up to a constant.
// In L_D, G's fill is detached (the D step does not train G) and the penalty differentiates
// through D twice (layers/losses.h gradient_penalty), so it reaches D's weights.
#include <functional>

#include "autograd/var.h"
#include "tensor/random.h"

namespace mograd {

enum class AdversarialForm { hinge, wgan };
const char* adversarial_form_name(AdversarialForm f);         // "hinge", "wgan"
AdversarialForm parse_adversarial_form(const std::string& name);  // throws on an unknown name

struct InpaintLossWeights {
  double alpha_gt = 10, feat = 1, dis = 1, gp = 10;
  AdversarialForm form = AdversarialForm::hinge;
};

using Critic = std::function<Var(const Var&)>;  // Y [B, T, N + 6] -> [B, 1]

// X_rec: the ground truth where M = 0, the fill where M = 1 (mask [B, T, 1]).
Var recompose(const Var& fill, const Tensor& truth, const Tensor& mask);

struct GeneratorLoss {
  Var total;
  double adversarial = 0, feat = 0, dis = 0;  // the unweighted terms
};
// fill = G(X_i) [B, T, N], truth X_gt, mask [B, T, 1], distance_a [N, 6].
GeneratorLoss generator_loss(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                             const Tensor& distance_a, const InpaintLossWeights& w);

struct DiscriminatorLoss {
  Var total;
  double real = 0, fake = 0, gp = 0;  // the two adversarial terms and L_gp, unweighted
};
// `fill` is detached here; t for U is drawn from `gen`.
DiscriminatorLoss discriminator_loss(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                                     const Tensor& distance_a, const InpaintLossWeights& w, Generator& gen);

}  // namespace mograd
