#pragma once
// The figure of `mograd eval corpus --svg`: the distributions and spectra behind the realism
// table, a corpus's clean and noisy tracks overlaid on each real capture.
//   1. jawOpen speed: the share of frames at or below each speed (an empirical CDF)
//   2. blink depth: the same for the peaks of the blinks
//   3. jawOpen power spectrum, each set's normalised to sum 1 (log10 power, log10 Hz)
//   4. the median over the real takes' moving channels of those normalised spectra
#include <string>
#include <vector>

#include "train/eval/realism.h"
#include "train/eval/svg_plot.h"

namespace mograd {

struct NamedMotion {
  std::string name;  // legend text: "clean", "noisy", a capture's file name
  const MotionSet* set = nullptr;
};

svg::Figure realism_figure(const std::vector<NamedMotion>& sets, const std::vector<std::string>& spectral_channels,
                           const std::string& title);

}  // namespace mograd
