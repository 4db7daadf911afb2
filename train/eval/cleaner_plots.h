#pragma once
// Curves like the thesis's Fig. 4.3–4.5 for `mograd eval cleaner --plots DIR`: a few seconds
// of a test sequence around its deepest blink, the noisy input, smoothing, the cleaner and
// the ground truth on eyelid, lip and brow channels.
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/models/cleaner.h"

namespace mograd {

// Writes DIR/fig4_3_blink.svg, DIR/fig4_4_face.svg and DIR/fig4_5_smoothing.svg (the
// directory is created); returns the paths.
std::vector<std::string> write_cleaner_plots(const std::string& dir, const std::vector<Sequence>& test, Cleaner& model,
                                             const std::vector<std::string>& channels);

// Fig. 4.7a/b: MSE and MAE against the training window, one curve per variant.
struct WindowPoint {
  std::string variant;
  double window_s, mse, mae;
};
// Writes DIR/fig4_7_window.svg and returns its path, or writes nothing and returns "" when
// the points hold fewer than two windows (no curve to draw).
std::string write_window_plot(const std::string& dir, std::vector<WindowPoint> points);

// The paths write_cleaner_plots writes, in that order.
std::vector<std::string> cleaner_plot_files(const std::string& dir);

}  // namespace mograd
