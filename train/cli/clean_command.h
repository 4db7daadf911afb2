#pragma once
// `mograd clean`: apply a trained cleaner (ch. 4) to a dataset, a CSV file, or a live
// stream of CSV rows on stdin (--stream), one cleaned row out per row in, as it arrives.
#include <CLI/CLI.hpp>
#include <string>

namespace mograd {

struct CleanArgs {
  std::string model, in, out;
  bool stream = false;
  double fps = 0.0;  // Live Link Face timecode rate; 0: inferred (whole files) or 60 (--stream)
  bool bf16 = false;      // stream bf16 weights (CleanerStream)
  int frame_threads = 1;  // threads each frame is split over (CleanerStream slices)
  bool raw = false;       // write the estimate unclipped (default: clipped to [0, 1])
};

void add_clean_command(CLI::App& app, CleanArgs& args);
int run_clean(const CleanArgs& args);

}  // namespace mograd
