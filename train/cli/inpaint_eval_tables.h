#pragma once
// Tables 6.3 and 6.4 of `mograd eval inpaint` (train/cli/inpaint_eval_command.h), as text
// beside the thesis's figures or as JSON rows, and the claims they test. (This header keeps
// ch. 5's evaluation types out of the command, whose ch. 4 ones share their names.)
#include <cstdint>
#include <string>
#include <vector>

#include "tensor/tensor.h"
#include "train/data/sequence.h"
#include "train/eval/editing_effort.h"
#include "train/eval/thesis_claim.h"
#include "train/models/inpaint_gan.h"

namespace mograd {

// One edit of Table 6.3: the fill of frames [start, start + effort.frames) of a sequence.
struct EffortRow {
  std::string sequence;
  std::int64_t start = 0, sequence_frames = 0;
  EditingEffort fill, truth;  // the GAN's fill, and the real motion of the same frames
  double seconds = 0;         // the generator on the whole sequence
};

// Per edit, then their mean; `method` names the GAN ("gan_visemes").
void print_effort_table(const std::string& method, const std::vector<EffortRow>& rows, bool json);

// Table 6.4 (train/eval/controls_comparison.h): `generator`, trained with controls
// guidance (`controls` its control distances), beside the ch. 5 models of
// `editing_paths` (`mograd train regressor`, ours or Holden) on the whole takes `test` of
// dataset `ds` (read from `data_path`), beside the thesis's figures (Holden 0.016, ch. 5 0.018,
// GAN 0.014); returns whether the GAN is best, as the thesis found. A ch. 5 model that did not
// hold out every subject of `test`, or has other channels than `ds`, is an error naming it.
ThesisClaim controls_table(InpaintGenerator& generator, const DistanceMap& controls,
                            const std::vector<std::string>& editing_paths, const std::vector<Sequence>& test,
                            const Dataset& ds, const std::string& data_path, std::uint64_t seed, bool json);

}  // namespace mograd
