#pragma once
// `mograd edit`: ch. 5's editing from control curves. Reads a take (a mograd dataset or a
// CSV, as `mograd import` reads it), measures its control curves on the model's rig,
// applies the edits (train/models/control_edits.h: expressions or a controls CSV), runs the
// model on the whole take and writes the result (.h5, or CSV as `mograd export` writes it).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/models/editing_system.h"

namespace mograd {

struct EditArgs {
  std::string model, in, seq, controls, out, controls_out, output, layout, plot;  // layout "": the input's
  bool whole_take = false, raw = false, fit_controls = true;
};

// How an edit is written back into the take.
struct EditOptions {
  // false (the default): the frames whose controls the edit changed take the model's
  // output, blended into the input's own frames over kEditBlendFrames either side, and
  // every other frame is the input's; true: the whole take is rebuilt from its controls.
  bool whole_take = false;
  // false: the weights are clipped to their range [0, 1] (what an animation tool takes).
  bool raw = false;
  // true: the frames the edit changed (every frame with whole_take) are fitted to their
  // controls (control_fit.h) after the model; false: the model's output as it is (the
  // thesis's system alone).
  bool fit_controls = true;
};
inline constexpr std::int64_t kEditBlendFrames = 8;

void add_edit_command(CLI::App& app, EditArgs& args);
int run_edit(const EditArgs& args);

// The frames [T] on which `after` (edited control curves [T, D]) differs from `before`.
std::vector<bool> changed_frames(const Tensor& before, const Tensor& after);

// The edit itself, without files: the take's clean track [T, C] in the model's channels →
// the edited animation; `controls_out`, when not null, receives the edited control curves.
// What `mograd edit` times, and what bench/bench_edit.cpp measures.
Tensor edit_take(EditingSystem& model, const Tensor& weights, const std::string& controls, EditingMethod method,
                 Tensor* controls_out = nullptr, const EditOptions& options = {});

}  // namespace mograd
