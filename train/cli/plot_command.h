#pragma once
// `mograd plot F.h5 --seq ID --channels a,b,c --out F.svg`: curves of one sequence over
// time, one panel per channel with the clean and noisy tracks (and the visemes as a
// labelled strip when the sequence has them), as a standalone SVG.
// `mograd plot --log M.log.csv [--out F.svg]`: a training's per-epoch log, every metric
// against the epoch (train/report/training_curves.h); by default beside the log, as M.log.svg.
#include <CLI/CLI.hpp>
#include <string>

#include "train/data/sequence.h"
#include "train/eval/svg_plot.h"

namespace mograd {

struct PlotArgs {
  std::string file, seq, channels, out;
  std::string log{};  // a training log instead of a dataset (default: none, so {file, seq, channels, out} still reads)
};

// Where `plot --log` writes by default: M.log.csv → M.log.svg.
std::string default_log_svg(const std::string& log_csv);

void add_plot_command(CLI::App& app, PlotArgs& args);
int run_plot(const PlotArgs& args);

// The figure run_plot writes, from a dataset in memory. `channels` is a comma-separated
// list matched case-insensitively; `where` names the dataset in errors (a file name).
// Fails with a mograd::Error for an unknown sequence (listing a few ids) or channel
// (listing the available ones).
svg::Figure sequence_figure(const Dataset& dataset, const std::string& seq, const std::string& channels,
                            const std::string& where);

}  // namespace mograd
