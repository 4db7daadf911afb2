#pragma once
// What the chapter 6 generator reads, built from a batch of ground-truth windows: the
// random masks of training, the keyframes inside them, and the guidance of each kind
// (train/models/inpaint_gan.h lists the kinds and their features).
#include <cstdint>

#include "tensor/random.h"
#include "train/data/windows.h"
#include "train/models/inpaint_gan.h"

namespace mograd {

// Erased whole frames, [B, T, 1] (1 = erased), float32. Per sample 1–3 segments, each of
// 1 + ⌊u²·T⌋ frames (u ~ U(0, 1)) at a uniform start: lengths from one frame to the whole
// sequence, short ones likelier (the median segment is a quarter of the window), so the
// network meets both small edits and filling a whole take (the thesis: "number and length
// chosen randomly").
Tensor random_frame_mask(std::int64_t batch, std::int64_t frames, Generator& gen);
// The same for a batch of windows, each sample's segments inside its real frames (a padded
// window's gap never covers padding); the draws are the above's when no window is padded.
Tensor random_frame_mask(const Batch& batch, Generator& gen);

// Keyframes inside the erased frames, [B, T, 1]: walking through each erased run, the next
// keyframe comes 1 + ⌊u · max_spacing_s · fps⌋ frames after the last (the thesis's spacing
// "between 0 and 0.8 seconds", at least one frame), the first at a random offset.
Tensor random_keyframes(const Tensor& mask, double fps, Generator& gen, double max_spacing_s = 0.8);

// Padding (a window of a take shorter than the GAN's window, Batch::valid) is the neutral
// face: X_i, z and C are 0 there and M is 0 ("kept"), whatever the batch holds. Why pad, not
// adapt the length: the critic's Linear layer is sized by the window, so it can only score
// full windows, and a batch of one tensor needs one length; the BiLSTM could run shorter,
// but then padded and unpadded windows could not share a batch. Why the neutral face, not
// the repeated last frame the batch holds: that frame may be erased, and holding it would
// show the generator the truth of the gap, and show the critic a seam (fill, then the held
// truth) that real windows never have. Neutral padding is the same in Y_gt and Y_rec
// (inpaint_loss.h), so the critic cannot tell real from fake by it, and the losses leave it out.
struct InpaintInputs {
  Tensor masked;      // X_i = (1 − M) ⊙ X_gt   [B, T, N]
  Tensor mask;        // M                       [B, T, 1]
  Tensor noise;       // z ~ N(0, 1)             [B, T, 1]
  Tensor constraint;  // M ⊙ C_gt               [B, T, F], undefined for no guidance
  Tensor valid;       // Batch::valid            [B, T, 1], undefined when no window is padded
};

// z ~ N(0, 1) per frame [B, T, 1] from `gen`, 0 where `valid` (when defined) is 0.
Tensor inpaint_noise(std::int64_t batch, std::int64_t frames, const Tensor& valid, Generator& gen);

// The generator's inputs for `batch` (its clean track is X_gt) under `mask`. Keyframes are
// drawn here (at `fps`); noisy guidance needs the batch's noisy track, visemes its visemes,
// controls the rig's 8 control distances over the N channels (relative to the neutral face,
// as the critic's). A missing one is an error naming the guidance.
InpaintInputs make_inpaint_inputs(InpaintGuide guide, const Batch& batch, const Tensor& mask,
                                  const DistanceMap& controls, double fps, Generator& gen);

}  // namespace mograd
