#pragma once
// The chapter 6 losses (seed eq. 6.1–6.3, THESIS.md Model 3), with
//   X_rec = (1 − M) ⊙ X_gt + M ⊙ G(X_i),   Y = X ⊕ (D(X) − D(0)) (critic_input, the 6 loss distances)
//
//   L_feat = mean(α_gt (1 − M) ⊙ |G − X_gt| + M ⊙ |G − X_gt|)                       (6.1)
//            (by default α_gt weighs M instead, and |·| may be (·)²: see InpaintLossWeights)
//   L_dis  = mean((D(G) − D(X_gt))²)  eq. 4.8's first term: ch. 6 has no tracker input whose
//                                    distances the second term (α_dis ‖D_i − D̂‖²) would use
//   L_G    = w_adv E[1 − D(Y_rec)] + w_feat L_feat + w_dis L_dis                    (6.2)
//            (w_adv = 1 in the thesis, 0.05 by default: see InpaintLossWeights)
//            + w_marg L_marg, mograd's (train/models/marginal_loss.h): 0 here, 0.1 in `train inpaint`
// D(X) the rig's loss distances, measured through its DistanceMap (nonlinear in X).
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
// Padded frames (`valid` 0: windows of takes shorter than the GAN's window, inpaint_inputs.h)
// are the neutral face in both Y_gt and Y_rec, whatever the truth and the fill hold there,
// so the critic sees the same padding in real and fake; L_feat and L_dis are means over the
// real frames only, and L_gp's ⊙ M already leaves padding out (M is 0 there). `valid`
// undefined: every frame is real, and the numbers are those of the formulas above.
// In L_D, G's fill is detached (the D step does not train G) and the penalty differentiates
// through D twice (layers/losses.h gradient_penalty), so it reaches D's weights.
#include <functional>
#include <vector>

#include "autograd/var.h"
#include "tensor/random.h"
#include "train/face/distance_map.h"

namespace mograd {

enum class AdversarialForm { hinge, wgan };
const char* adversarial_form_name(AdversarialForm f);         // "hinge", "wgan"
AdversarialForm parse_adversarial_form(const std::string& name);  // throws on an unknown name

// Two departures from the thesis's set-up, both measured by the seconds-long training test
// (tests/train/test_inpaint_quality.cpp), each with a switch back to the thesis:
//  - `adversarial` weighs L_G's adversarial term (the thesis: 1). Against L_feat, a mean
//    over every element of which the erased frames are a fraction, an unweighted critic
//    term (unbounded scores, gradient norm ~1 per sample under the penalty) drowns the
//    reconstruction: the fill drifted to worse than zero-filling within seconds and the
//    game oscillated. 0.05 follows the small adversarial weights of the inpainting papers
//    the thesis builds on (SC-FEGAN, Jo & Park 2019: β = 0.001).
//  - α_gt weighs the erased frames (`alpha_on_kept` = false), not the kept ones as the
//    thesis writes (6.1): the kept frames are thrown away by the recomposition, so α_gt on
//    them trains an identity nobody sees while the fill, the only output that matters,
//    gets the small weight. Inpainting losses weigh the hole (Yu et al. 2019, Jo & Park).
// and one more, the default of `train inpaint` but not of this struct:
//  - `feat_squared` makes L_feat a mean of squared errors (the thesis's is absolute). The gaps
//    are scored by MSE, and under |·| the best fill of a long gap is the per-frame median,
//    which for speech sits close to the straight line through the gap: what a fill gains over
//    the line by drawing towards the pose its context holds barely shows in |·|.
struct InpaintLossWeights {
  double alpha_gt = 10, feat = 1, dis = 1, gp = 10;
  bool feat_squared = false;  // the thesis: false
  // > 1: the variety form of L_G (generator_loss_of_draws; mograd's, the thesis has 1).
  int variety = 1;
  double adversarial = 0.05;  // the thesis: 1
  double marginal = 0;        // L_marg's weight (train/models/marginal_loss.h; the thesis has none)
  bool alpha_on_kept = false; // the thesis: true
  AdversarialForm form = AdversarialForm::hinge;
};

using Critic = std::function<Var(const Var&)>;  // Y [B, T, N + 6] -> [B, 1]

// X_rec: the ground truth where M = 0, the fill where M = 1 (mask [B, T, 1]), 0 where
// `valid` (undefined: all real) is 0.
Var recompose(const Var& fill, const Tensor& truth, const Tensor& mask, const Tensor& valid = Tensor());

struct GeneratorLoss {
  Var total;
  double adversarial = 0, feat = 0, dis = 0, marginal = 0;  // the unweighted terms (marginal: 0 when w_marg is)
};
// fill = G(X_i) [B, T, N], truth X_gt, mask [B, T, 1], the rig's 6 loss distances over N channels.
GeneratorLoss generator_loss(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                             const DistanceMap& loss_distances, const InpaintLossWeights& w, const Tensor& valid = Tensor());

// The variety form of L_G (mograd's; the "variety loss" of Gupta et al. 2018, Social GAN):
// `fills` are the generator's fills of the same inputs from K different noise draws. L_feat
// is, for each window, the lowest of the K fills' L_feat (the fill nearest the truth),
// averaged over the windows; the adversarial term and L_dis are the K fills' means. Only the
// nearest fill is pulled towards the truth, so the K draws are free to be K different
// plausible fills where one regression fill would settle on their mean; the critic keeps
// every draw plausible. One fill gives generator_loss exactly.
GeneratorLoss generator_loss_of_draws(const Critic& critic, const std::vector<Var>& fills, const Tensor& truth,
                                      const Tensor& mask, const DistanceMap& loss_distances, const InpaintLossWeights& w,
                                      const Tensor& valid = Tensor());

struct DiscriminatorLoss {
  Var total;
  double real = 0, fake = 0, gp = 0;  // the two adversarial terms and L_gp, unweighted
};
// `fill` is detached here; t for U is drawn from `gen`.
DiscriminatorLoss discriminator_loss(const Critic& critic, const Var& fill, const Tensor& truth, const Tensor& mask,
                                     const DistanceMap& loss_distances, const InpaintLossWeights& w, Generator& gen,
                                     const Tensor& valid = Tensor());

}  // namespace mograd
