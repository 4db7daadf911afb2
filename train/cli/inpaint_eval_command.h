#pragma once
// `mograd eval inpaint`: chapter 6's gap filling of long occlusions on the test split, the
// GAN against linear and cubic (Hermite) interpolation: MSE inside the gap, how close the
// fill's velocity and acceleration come to real motion's, blink and lip-closure rates, the
// share of bilabials that close the mouth, optionally the ch. 4 cleaner on the same gaps
// (beside noisy guidance); Table 6.3's editing effort of each fill (cubic Bézier control
// points, train/eval/editing_effort.h) and the generator's time on its whole sequence;
// with --editing / --holden beside a controls-guided GAN, Table 6.4 (train/eval/
// controls_comparison.h); then the thesis's claims marked holds / does not hold.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace mograd {

struct InpaintEvalArgs {
  std::string model, data, group = "speech";
  std::string cleaner;  // a ch. 4 cleaner scored on the same gaps (optional)
  std::string editing, holden;  // ch. 5 models for Table 6.4 beside a controls-guided GAN (optional)
  std::int64_t gap = 75;  // frames at 25 fps: 3 s, the thesis's long occlusions
  std::int64_t gaps_per_window = 1;
  std::uint64_t seed = 7;
  bool json = false;
  bool whole_takes = false;  // also §6.3.3.2's whole erased takes (noisy guidance)
};

void add_inpaint_eval_command(CLI::App& eval, InpaintEvalArgs& args);
int run_inpaint_eval(const InpaintEvalArgs& args);

}  // namespace mograd
