#pragma once
// Training curves, from the per-epoch CSV log the training loop writes beside each
// checkpoint (train/loop/training_run.h: epoch, seconds, the trainer's metrics, val_loss,
// best): every metric against the epoch, one panel each (their scales differ by orders of
// magnitude: an MSE of 0.003 beside a learning rate or a GAN's hinge loss), as an SVG
// figure. Used by the report and by `mograd plot --log`.
#include <string>
#include <vector>

#include "train/eval/svg_plot.h"

namespace mograd::report {

struct TrainingLog {
  std::vector<std::string> header;            // "epoch" first
  std::vector<std::vector<double>> columns;   // per header entry, one value per epoch row
};

// Reads a log; a missing file, an empty one, a header that does not start with "epoch", a
// row with another cell count than the header or a cell that is not a number is an error
// naming the file, the line (and column) and what was expected. "inf" and "nan" are numbers
// (a validation loss before the first finite one); the figure leaves them out.
TrainingLog read_training_log(const std::string& log_csv);

// A panel per metric (every column but epoch and the bookkeeping columns seconds and best).
svg::Figure training_curve_figure(const TrainingLog& log, const std::string& title);

// The figure of one log file, as an SVG document.
std::string training_curve_svg(const std::string& log_csv, const std::string& title);

}  // namespace mograd::report
