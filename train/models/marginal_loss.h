#pragma once
// L_marg (mograd's, not the thesis's): how far the fills' values and steps are distributed
// from the truth's inside the erased frames, timing aside.
//
// Why: L_feat's minimiser, for what the generator cannot read off its inputs (when a blink
// falls in an unguided gap, say), is the conditional mean: a blink placed anywhere but at
// the truth's moment costs L_feat, so fills that L_feat trains do not blink, and the critic,
// one term among several, does not make them (docs/inpainting.md, `--w-marg`). L_marg
// does not care when: a blink costs it nothing wherever it falls, and a fill without any
// misses the top of the eyelids' distribution. The steps' changes are there for the fills'
// texture: fills whose steps are distributed as the truth's can still reverse them every
// frame, a buzz that moves no more than real motion but accelerates three times as hard
// (bench/RESULTS.md 2026-12-25 16:33).
//
// For each feature k (the N channels and the 6 loss distances, critic_input's features) the
// values at the batch's erased real frames, sorted, against the truth's there, sorted too:
//
//   L_marg = mean_k [ mean_i (sort(F_k)_i − sort(X_k)_i)² / (var(X_k) + ε) ]
//          + the same for the steps F[t] − F[t−1] whose two frames are both erased,
//          + the same for the steps' changes F[t] − 2F[t−1] + F[t−2] whose three are,
//
// each the squared 1-D Wasserstein-2 distance between the two empirical distributions over
// the truth's variance there, in the batch (so that every feature and the steps weigh alike;
// weighing by the training takes' variance instead did worse, bench/RESULTS.md 2026-12-25
// 06:55). Its gradient flows through the sort as through index_select (the order is a
// constant of the values).
#include "autograd/var.h"
#include "tensor/tensor.h"
#include "train/face/distance_map.h"

namespace mograd {

// fill [B, T, N], truth [B, T, N], mask [B, T, 1] (1 = erased), valid [B, T, 1] or undefined
// (all real). A rank-0 0 when no frame is erased.
Var marginal_loss(const Var& fill, const Tensor& truth, const Tensor& mask, const DistanceMap& loss_distances,
                  const Tensor& valid = Tensor());

}  // namespace mograd
