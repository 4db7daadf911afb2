#pragma once
// A training curve per model, from the per-epoch CSV log the training loop writes beside
// each checkpoint (train/loop/training_run.h: epoch, seconds, the trainer's metrics,
// val_loss, best): every metric against the epoch, as an SVG figure.
#include <string>

namespace mograd::report {

// The figure for one log file; fails naming the file when it is not such a log.
std::string training_curve_svg(const std::string& log_csv, const std::string& title);

}  // namespace mograd::report
