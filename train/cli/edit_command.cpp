#include "train/cli/edit_command.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/cli/edit_plot.h"
#include "train/cli/output_path.h"
#include "train/cli/take_io.h"
#include "train/data/csv.h"
#include "train/data/dataset_io.h"
#include "train/io/text_file.h"
#include "train/models/control_edits.h"

namespace mograd {

Tensor edit_take(EditingSystem& model, const Tensor& weights, const std::string& controls, EditingMethod method,
                 Tensor* controls_out, const EditOptions& options) {
  const Tensor measured = model.layout().measure(weights);
  Tensor distances = measured.clone();
  if (!controls.empty()) {
    if (is_csv_path(controls) || std::filesystem::exists(controls)) apply_control_csv(distances, controls, model.layout());
    else apply_control_edits(distances, parse_control_edits(controls, model.layout()));
  }
  if (controls_out) *controls_out = distances;
  return apply_control_edit(model, weights, measured, distances, method, options);
}

void add_edit_command(CLI::App& app, EditArgs& a) {
  CLI::App* cmd = app.add_subcommand("edit", "Edit a take through its control curves with a chapter 5 model");
  cmd->add_option("--model", a.model, "A model of `mograd train regressor`")->required()->check(CLI::ExistingFile);
  cmd->add_option("--in", a.in, "The take: a dataset (.h5) or a CSV (Live Link Face or plain, as mograd import reads)")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--seq", a.seq, "Sequence id, when the dataset holds several");
  cmd->add_option("--controls", a.controls,
                  "Edits such as 'mouth_corners*1.3@40:120; eyelids=0.05@200:210', or a controls CSV (see --controls-out)");
  cmd->add_option("--out", a.out, "The edited take: .h5, or .csv")->check(in_existing_directory())->required();
  cmd->add_option("--controls-out", a.controls_out, "Also write the (edited) control curves as a controls CSV")->check(in_existing_directory());
  cmd->add_option("--output", a.output, "ours (default: regressor + autoencoder), regressor (alone), holden (a baseline model)");
  cmd->add_option("--layout", a.layout, "CSV output: plain or llf (Live Link Face); default: a CSV input's own, else plain")
      ->check(CLI::IsMember({"plain", "llf"}));
  cmd->add_flag("--whole-take", a.whole_take,
                "Rebuild the whole take from its controls (by default only the edited frames change, blended into the "
                "take over 8 frames either side)");
  cmd->add_flag("--raw", a.raw, "Write the model's output as it is (by default the weights are clipped to [0, 1])");
  cmd->add_flag("!--no-control-fit", a.fit_controls,
                "The system's output alone, as the thesis has it (by default the edited frames are fitted to their "
                "controls through the rig after it)");
  cmd->add_option("--plot", a.plot,
                  "An SVG of the edit in frames, the edited frames marked: each changed control (before, target, after) "
                  "and the channels it moved most")
      ->check(in_existing_directory());
  refuse_outputs_over_inputs(cmd, {{"--out"}, {"--controls-out"}, {"--plot"}}, {"--model", "--in", "--controls"});
}

int run_edit(const EditArgs& a) {
  const auto model = EditingSystem::load(a.model);
  // By default the system's own output: ours (regressor + autoencoder), or a baseline's holden.
  const EditingMethod method = a.output.empty() ? model->methods().back() : parse_editing_method(a.output);
  if (std::find(model->methods().begin(), model->methods().end(), method) == model->methods().end())
    fail("{}: this model has no '{}' output", a.model, editing_method_name(method));
  const std::vector<std::string>& channels = model->layout().channels;
  const Take take = read_take(a.in, a.seq, channels, "edit");
  const auto start = std::chrono::steady_clock::now();
  Tensor controls;
  const Tensor edited =
      edit_take(*model, take.model_view.clean, a.controls, method, &controls, {.whole_take = a.whole_take, .raw = a.raw, .fit_controls = a.fit_controls});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!a.controls_out.empty()) write_text_atomically(a.controls_out, format_control_csv(controls, model->layout()));
  const std::int64_t frames = take.sequence.frames();
  std::optional<CsvLayout> layout;
  if (!a.layout.empty()) layout = a.layout == "llf" ? CsvLayout::live_link_face : CsvLayout::plain;
  write_take(a.out, take, with_model_channels(take, edited), layout);
  fmt::print("{}: {} frames edited with {} ({}) in {:.1f} ms\n", a.out, frames, a.model, editing_method_name(method), ms);
  if (!a.plot.empty()) {
    const Tensor& before = take.model_view.clean;
    plot_edit(a.plot, model->layout(),
              {.title = fmt::format("{}: {} by {} ({})", a.in, a.controls.empty() ? "no edit" : a.controls, a.model,
                                    editing_method_name(method)),
               .before = &before,
               .after = &edited,
               .targets = &controls});
    fmt::print("{}: plot of the edit\n", a.plot);
  }
  return 0;
}

}  // namespace mograd
