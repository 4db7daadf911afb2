#pragma once
// `mograd edit`: ch. 5's editing from control curves. Reads a take (a mograd dataset or a
// CSV, as `mograd import` reads it), measures its control curves on the model's rig,
// applies the edits (train/models/control_edits.h: expressions or a controls CSV), writes
// them back into the take (train/models/take_edit.h) and writes the result (.h5, or CSV as
// `mograd export` writes it).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "train/data/sequence.h"
#include "train/models/editing_system.h"
#include "train/models/take_edit.h"

namespace mograd {

struct EditArgs {
  std::string model, in, seq, controls, out, controls_out, output, layout, plot;  // layout "": the input's
  bool whole_take = false, raw = false, fit_controls = true;
};

void add_edit_command(CLI::App& app, EditArgs& args);
int run_edit(const EditArgs& args);

// The edit itself, without files: the take's clean track [T, C] in the model's channels →
// the edited animation; `controls_out`, when not null, receives the edited control curves.
// What `mograd edit` times, and what bench/bench_edit.cpp measures.
Tensor edit_take(EditingSystem& model, const Tensor& weights, const std::string& controls, EditingMethod method,
                 Tensor* controls_out = nullptr, const EditOptions& options = {});

}  // namespace mograd
