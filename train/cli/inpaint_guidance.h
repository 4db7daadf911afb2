#pragma once
// `mograd inpaint`'s guidance: the constraint C [T, F] its model's kind reads
// (train/models/inpaint_gan.h), from the file the user gives or, for a dataset's take, from
// the take's own noisy track or visemes.
//   --keyframes K.csv  rows of frames whose values are kept: the take's columns (every
//                      channel of the model) and a `frame` column (0-based frame index), or
//                      the take's time column (each row goes to the nearest frame in time)
//   --noisy N.csv      a noisy track in the take's layout, one row per frame of the take
//   --visemes V.csv    `frame,viseme` rows: from that frame on (until the next row) the class,
//                      an index 0..17 or its name (Table 6.1, as "M+B+P"; case-insensitive);
//                      frames before the first row are silence
// A file of another kind than the model's, or none where the model needs one, is an error
// naming the option the model expects.
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/models/inpaint_gan.h"

namespace mograd {

struct InpaintGuidanceFiles {
  // Default member initializers, so `{.visemes = p}` names only the file it gives (GCC warns
  // of the other members otherwise).
  std::string keyframes{}, noisy{}, visemes{};
};

// `take`: time [T], clean [T, N] in `channels` (the model's), and, when it came from a
// dataset, its noisy track (same channels) and visemes. Undefined for guide none.
Tensor read_inpaint_guidance(InpaintGuide guide, const InpaintGuidanceFiles& files, const Sequence& take,
                             const std::vector<std::string>& channels, const std::string& model_path);

}  // namespace mograd
