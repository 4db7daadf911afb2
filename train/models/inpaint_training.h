#pragma once
// Training the chapter 6 inpainting GAN (`mograd train inpaint`).
//
// Data: the sequences of one group (default "speech", the B3D(AC)²-like set with visemes
// and noisy twins), resampled to 25 fps, cut into windows of config.frames (200) frames;
// a take shorter than that is one window, padded and left out of every loss (inpaint_inputs.h),
// and its random gaps lie inside its real frames.
// Each batch draws fresh masks (and keyframes), then
//   D step: L_D on the detached fill (hinge or WGAN, + w_gp L_gp), Adam on D;
//   G step: L_G with the updated D, Adam on G;
// both Adam at lr 1e-3 (the seed). Validation (the val split, evaluation mode, masks from a
// fixed seed so epochs compare) measures the fills over the erased frames (InpaintValidation),
// and the selection (InpaintSelection) scores them: what the best checkpoint keeps; linear
// interpolation's on the same masks is printed beside it, the fill to beat. The epoch's log row and summary hold L_G, L_D, L_gp and their terms.
//
// Checkpoint weights are the generator's under "gen." and the discriminator's under "disc.",
// the two optimizers' states under "gen." and "disc." likewise.
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "optim/adam.h"
#include "train/data/sequence.h"
#include "train/loop/training_run.h"
#include "train/models/inpaint_gan.h"
#include "train/models/inpaint_inputs.h"
#include "train/models/inpaint_loss.h"
#include "train/models/inpaint_validation.h"

namespace mograd {

inline constexpr double kInpaintFps = 25.0;

struct InpaintTrainOptions {
  std::string group = "speech";  // "" = every sequence
  double overlap = 0.5;          // between consecutive windows of a sequence
  std::int64_t batch = 32;
  double lr = 1e-3;
  std::int64_t max_batches_per_epoch = 0;  // 0 = every window once per epoch
  // 0: each batch whole (inpaint_iteration); K: in K chunks (inpaint_training_chunks.h), the
  // same bits on N <= K MPI ranks as in one process with K.
  int chunks = 0;
  InpaintLossWeights loss;
  InpaintSelection select = InpaintSelection::error;
  // Replace config.distance_scale by rms(weights) / rms(distances) over the training
  // sequences (inpaint_gan.h); false keeps the config's (1 = the thesis's raw centimetres).
  bool fit_distance_scale = true;
  std::uint64_t seed = 1;
  TrainingRunOptions run;
};

// A sequence at the GAN's 25 fps (resampled unless it is at 25 already).
Sequence at_inpaint_rate(const Sequence& s);
// The sequences of `split` ("" = all) in `group` ("" = any), at their own rate, and at 25 fps.
std::vector<Sequence> split_sequences(const Dataset& ds, const std::string& split, const std::string& group);
std::vector<Sequence> inpaint_sequences(const Dataset& ds, const std::string& split, const std::string& group);

// L_marg's weight when none is given (`train inpaint --w-marg`): 0.1, where a gap's fill is
// more than its guidance tells and L_feat alone settles on the conditional mean; 0 under
// controls guidance, where the eight controls tell nearly all of it: there L_marg doubled
// Table 6.4's MSE on the thesis corpus (bench/RESULTS.md, 2026-12-25 11:37–12:10).
double default_marginal_weight(InpaintGuide guide);

// "L1" or "MSE": the validation error of a training with these weights.
const char* validation_error_name(const InpaintLossWeights& w);

struct InpaintTrainResult {
  double best_score = 0;         // the selection's (val_loss in the log)
  InpaintValidation best;        // the best epoch's figures (NaN if a resumed run found no better epoch)
  InpaintValidation linear;      // linear interpolation's, on the same masks
  std::int64_t best_epoch = 0, epochs = 0;
  double seconds = 0;
};

// Trains on ds's train split (validating on val) and writes options.run.out.
// `config.channels` must be ds.channels; ds needs a rig (the loss distances; the controls).
InpaintTrainResult train_inpaint(const Dataset& ds, const InpaintConfig& config, const InpaintTrainOptions& options);

// One training iteration on a batch, what train_inpaint runs per batch (and `mograd bench
// inpaint` times): the D step (L_D on G's fill, computed without a graph, with the gradient
// penalty; Adam on D), then the G step (L_G against the updated D; Adam on G). `truth` is
// X_gt [B, T, N], `in` the generator's inputs under in.mask; the penalty's interpolation
// weights are drawn from `gen`.
// `step_ok`, when given, is asked between each backward and its optimizer step
// (TrainingRun::step_ok): false skips the step, and a skipped D step skips the G step too.
struct InpaintIterationLosses {
  GeneratorLoss g;
  DiscriminatorLoss d;
  bool skipped = false;  // a step was skipped: the batch trained nothing (or only D)
};
enum class GanStep { discriminator, generator };
using GanStepCheck = std::function<bool(GanStep step, const Metrics& terms)>;
InpaintIterationLosses inpaint_iteration(InpaintGenerator& g, InpaintDiscriminator& d, Adam& opt_g, Adam& opt_d,
                                         const InpaintInputs& in, const Tensor& truth, const DistanceMap& loss_distances,
                                         const InpaintLossWeights& w, Generator& gen, const GanStepCheck& step_ok = {});

// The two networks of a checkpoint written by train_inpaint, rebuilt from the checkpoint's
// config alone (InpaintConfig::read_from; the adversarial form and loss weights beside it),
// in evaluation mode; a missing or bad key, name or shape is an error naming `path`.
// Checkpoint config keys: InpaintConfig's "inpaint.*", plus "inpaint.loss" (hinge|wgan),
// "inpaint.alpha_gt", "inpaint.alpha_on" (erased|kept), "inpaint.w_adv", "inpaint.w_feat",
// "inpaint.w_dis", "inpaint.w_gp", "inpaint.group",
// "inpaint.feat_loss" (absolute|squared; absent in older files: absolute), "inpaint.overlap", "inpaint.lr".
struct InpaintNetworks {
  InpaintConfig config;
  InpaintLossWeights loss;
  // Replace config.distance_scale by rms(weights) / rms(distances) over the training
  // sequences (inpaint_gan.h); false keeps the config's (1 = the thesis's raw centimetres).
  bool fit_distance_scale = true;
  std::shared_ptr<InpaintGenerator> gen;
  std::shared_ptr<InpaintDiscriminator> disc;
};
InpaintNetworks load_inpaint_networks(const std::string& path, Generator& gen);

}  // namespace mograd
