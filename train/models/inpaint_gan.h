#pragma once
// The generative inpainting networks of chapter 6 (THESIS.md, Model 3).
//
// Generator G: per frame it reads
//   X_i = (1 − M) ⊙ X_gt   the masked animation                     [N]
//   M                      the mask, 1 where the frame is erased     [1]
//   z ~ N(0, 1)            one noise value                           [1]
//   C = M̃ ⊙ C_gt           the guidance of the network's kind, zeros [F] (F = 0 for none)
// through 2 BiLSTM layers of 128 units (or BiGRU, InpaintConfig::cell) (dropout 0.3 between them, training only) and a dense
// layer to the N blendshapes: [B, T, N + 2 + F] -> [B, T, N]. The mask is one column, not
// the thesis's L × N matrix: the thesis erases whole frames, so its N columns are equal.
//
// Discriminator D: reads Y = X ⊕ (D(X) − D(0)) [B, T, N + 6] (the distances scaled inside by
// config.distance_scale), the animation beside its 6 loss distances (measured on the rig,
// relative to the neutral face: a constant offset the first convolution's bias could absorb,
// and without it every input is near 0; on a linear rig it is X·A). Four
// Conv1D (kernel 3, stride 2, padding 1), channels 64/32/16/8, each under spectral
// normalisation and followed by LeakyReLU(0.2), then a Linear layer from the flattened
// [T/16, 8] features to one score [B, 1]. The seed puts LeakyReLU "after every layer except
// the last one": the fully connected layer is that last one (a conv with no activation
// straight into a Linear would be two linear maps in a row). The Linear is not spectrally
// normalised: the seed normalises the convolutions.
//
// Guidance kinds (one trained network each) and their F:
//   none       0
//   keyframes  N + 1   the ground-truth frame at each keyframe, zeros elsewhere, plus a
//                      keyframe indicator (mograd's addition: without it a keyframe whose
//                      weights are 0 cannot be told from no keyframe)
//   noisy      N       the tracker's twin
//   visemes    18      one-hot class (Table 6.1)
//   controls   8       the rig's 8 "control" distances (ch. 5's control curves; Table 6.4)
// all multiplied by the frame mask: guidance is given only where the animation is erased.
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "layers/linear.h"
#include "layers/gru.h"
#include "layers/lstm.h"
#include "layers/spectral_norm.h"
#include "tensor/random.h"
#include "train/face/distance_map.h"

namespace mograd {

enum class InpaintGuide { none, keyframes, noisy, visemes, controls };

// What the generator reads in the erased frames and what its output is:
//   whole            zeros, and the whole fill (the thesis's G);
//   over-linear      zeros, and what it adds to the straight line through each gap
//                    (train/models/masked_linear_base.h; mograd's);
//   linear-residual  that straight line in place of the erased frames, and what it adds to
//                    it (mograd's, the default of `train inpaint`): an untrained generator fills
//                    as linear interpolation, the edges of a gap are exact from the start, and a
//                    correction that depends on where the line runs (back towards the pose the
//                    context holds, say) is a function of the frame's own input, not of a line
//                    the network must first rebuild from the gap's edges.
enum class InpaintFill { whole, over_linear, linear_residual };
const char* inpaint_fill_name(InpaintFill f);               // "whole", "over-linear", "linear-residual"
InpaintFill parse_inpaint_fill(const std::string& name);    // throws on an unknown name
const char* inpaint_guide_name(InpaintGuide g);       // "none", "keyframes", ...
InpaintGuide parse_inpaint_guide(const std::string& name);  // throws on an unknown name

struct InpaintConfig {
  std::vector<std::string> channels;  // the N blendshapes
  InpaintGuide guide = InpaintGuide::none;
  std::int64_t frames = 200;          // L: the discriminator's Linear is sized by it
  std::int64_t layers = 2;
  std::int64_t hidden = 128;
  // The generator's recurrent cell: the thesis's LSTM, or a GRU (layers/gru.h) of the same
  // layers and units (fewer weights: 3 gates against 4).
  RecurrentCellKind cell = RecurrentCellKind::lstm;
  InpaintFill fill = InpaintFill::whole;
  double dropout = 0.3;
  std::int64_t distances = 6;         // loss distances beside the animation in Y
  std::array<std::int64_t, 4> critic_channels{64, 32, 16, 8};
  double leaky_slope = 0.2;
  // The discriminator reads its distance columns × this (mograd's addition). The distances
  // are in cm, several times the blendshape weights in [0, 1], so unscaled they dominate the
  // critic's input and its gradient penalty; train_inpaint fits it to the training data
  // (rms of the weights / rms of the distances) and the checkpoint keeps it.
  double distance_scale = 1.0;
  Dtype dtype = Dtype::f32;           // f64 for gradient checks

  std::int64_t num_channels() const { return static_cast<std::int64_t>(channels.size()); }
  std::int64_t guide_features() const;      // F, by guide (table above)
  std::int64_t generator_inputs() const { return num_channels() + 2 + guide_features(); }
  std::int64_t critic_inputs() const { return num_channels() + distances; }
  std::int64_t critic_frames() const;       // T after the four stride-2 convolutions

  // The checkpoint's description of both networks ("inpaint.channels", ".guide", ".frames",
  // ".layers", ".hidden", ".cell" (absent in older files: lstm), ".fill" (absent: whole), ".dropout", ".distances", ".critic_channels", ".leaky_slope", ".distance_scale"):
  // enough to rebuild them from the file alone. read_from's errors name `path` and the key.
  // The dtype is not stored (checkpoints are f32).
  void write_to(std::map<std::string, std::string>& config) const;
  static InpaintConfig read_from(const std::map<std::string, std::string>& config, const std::string& path);
};

class InpaintGenerator : public Module {
 public:
  InpaintGenerator(const InpaintConfig& config, Generator& gen);
  std::string describe() const override;

  // masked [B, T, N], mask [B, T, 1], noise [B, T, 1], constraint [B, T, F] (undefined
  // when F = 0) -> G(X_i) [B, T, N]. Dropout (training mode) draws from `gen` of the
  // constructor, which must outlive the module: one seeded, checkpointed generator drives
  // a whole run.
  Var forward(const Var& masked, const Var& mask, const Var& noise, const Var& constraint);

 private:
  InpaintConfig config_;
  std::shared_ptr<UnaryModule> recurrent_;  // the BiLSTM or BiGRU: [B, T, inputs] -> [B, T, 2H]
  std::shared_ptr<Linear> out_;
};

class InpaintDiscriminator : public UnaryModule {
 public:
  InpaintDiscriminator(const InpaintConfig& config, Generator& gen);
  std::string describe() const override;

  // Y [B, T, N + 6] -> score [B, 1]. In training mode each spectral norm advances its power
  // iteration once per call (as PyTorch's).
  Var forward(const Var& y) override;
  SpectralNorm& conv(std::size_t i) { return *convs_[i]; }

 private:
  InpaintConfig config_;
  std::vector<std::shared_ptr<SpectralNorm>> convs_;
  std::shared_ptr<Linear> score_;
  Tensor column_scale_;  // [1, 1, N + 6]: 1 for the animation, distance_scale for the distances
};

// Y = X ⊕ (D(X) − D(0)): the animation [B, T, N] and its loss distances relative to the
// neutral face (X·A on a linear rig), differentiable in X to second order (the WGAN-GP
// penalty differentiates the critic's gradient).
Var critic_input(const Var& animation, const DistanceMap& loss_distances);

}  // namespace mograd
