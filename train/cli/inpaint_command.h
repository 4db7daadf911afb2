#pragma once
// `mograd inpaint`: ch. 6's generative editing. Reads a take (a mograd dataset or a CSV, as
// `mograd import` reads it), erases the frames of --mask, fills them with a trained
// inpainting generator under the guidance its kind reads (keyframes, a noisy track or
// visemes, from a file or from the dataset's own tracks), and writes the take back in its
// own form: CSV in the input's layout (export_csv), or a dataset. Frames outside the mask
// are the input's, bit for bit.
//
// --samples N draws N fillings from noise seeds --seed, --seed + 1, ...; with N > 1 each is
// written beside --out with its number before the extension (take.csv -> take_1.csv,
// take_2.csv, ...), so every output has the input's form. --plot draws a few filled
// channels (jaw, lips, eyelid) against linear interpolation over the gaps.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace mograd {

struct InpaintArgs {
  std::string model, in, seq, mask, keyframes, noisy, visemes, out, plot;
  std::int64_t samples = 1;
  std::uint64_t seed = 1;
  bool raw = false;  // the filled frames unclipped (default: clipped to [0, 1])
};

void add_inpaint_command(CLI::App& app, InpaintArgs& args);
int run_inpaint(const InpaintArgs& args);

// Where sample `k` (1-based) of `samples` is written: `out` itself for a single sample,
// else `out` with "_k" before its extension.
std::string inpaint_sample_path(const std::string& out, std::int64_t k, std::int64_t samples);

}  // namespace mograd
