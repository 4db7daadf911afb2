#pragma once
// Applying a trained chapter 6 generator to one whole take (`mograd inpaint`): the frames
// to fill, the guidance inside them and the fill. The generator is a BiLSTM and a per-frame dense layer, so it runs on a take of
// any length, not only the training window (the discriminator, sized by the window, is not
// used here).
#include <cstdint>
#include <string>
#include <vector>

#include "train/data/frame_gap.h"
#include "train/models/inpaint_gan.h"

namespace mograd {

// "a:b[,c:d...]" over a take of `frames` frames: the erased frames [a, b) of each range, each non-empty and
// inside [0, frames], no two overlapping; returned sorted by start. Errors quote `text`, name
// the range and say what was expected.
std::vector<FrameGap> parse_frame_ranges(const std::string& text, std::int64_t frames);

// The frame mask M [T] (1 = erased) of `gaps`.
std::vector<float> gap_mask(const std::vector<FrameGap>& gaps, std::int64_t frames);

// Keyframe guidance C [T, N + 1] (inpaint_gan.h): row `frames[k]` holds `values` row k and an
// indicator 1; every other row is 0. Frames must be inside [0, T).
Tensor keyframe_guidance(const std::vector<std::int64_t>& frames, const Tensor& values, std::int64_t total_frames);

// Viseme guidance C [T, 18]: the one-hot class of each frame (0..17).
Tensor viseme_guidance(const std::vector<int>& classes);

// The take `animation` [T, N] with `gaps` filled by `generator` (evaluation mode) from the
// noise of `seed`; `guidance` [T, F] is the ground-truth constraint of the generator's kind
// (undefined for none), masked here as in training. Frames outside the gaps are copied from
// `animation` bit for bit (the recomposition M ⊙ G + (1 − M) ⊙ X).
Tensor inpaint_take(InpaintGenerator& generator, const Tensor& animation, const std::vector<FrameGap>& gaps,
                    const Tensor& guidance, std::uint64_t seed);

}  // namespace mograd
