#pragma once
// Table 6.4 (ch. 6.4.2): the whole animation erased and rebuilt from the 8 control curves —
// the chapter 6 GAN with controls guidance beside chapter 5's systems (regressor only, the
// full regressor + autoencoder, the Holden et al. 2016 baseline), each run once over every
// frame of the same whole takes (no windows), MSE against the takes' clean tracks.
//
// Channels compared: those of ch. 5's lower-face and eyelid groups, the two groups the 8
// control distances drive (the GAN reads those 8 and nothing else). Ch. 5's upper-face network
// reads 4 brow distances the GAN is not given, so its channels are reported apart, and
// channels no ch. 5 group outputs are left out of both (the GAN's MSE over every channel is
// reported beside). Ch. 5's numbers come from evaluate_editing, so they are Table 5.1's.
#include <cstdint>
#include <vector>

#include "train/eval/editing_eval.h"
#include "train/models/inpaint_gan.h"

namespace mograd {

struct ControlsComparison {
  EditingReport editing;              // ch. 5's methods on the takes
  EditingScore gan;                    // the GAN, per group of editing.layout
  std::vector<std::size_t> compared;  // indices into editing.layout.groups: lower face, eyelids
  double gan_all_channels_mse = 0;
  std::int64_t compared_channels = 0;

  // MSE over the compared groups' channels, all frames, pooled over the takes.
  double mse(const EditingScore& score) const;
};

// `generator` (trained with controls guidance) and `systems` (ch. 5 models sharing one
// layout whose channels are the takes') on `takes`; `controls` the rig's control
// coefficients as the GAN was trained with. Noise of the GAN from `seed` (one sample per take).
ControlsComparison compare_from_controls(InpaintGenerator& generator, const DistanceMap& controls,
                                         const std::vector<EditingSystem*>& systems, const std::vector<Sequence>& takes,
                                         std::uint64_t seed);

}  // namespace mograd
