#include "train/cli/inpaint_eval_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "autograd/engine.h"
#include "tensor/error.h"
#include "tensor/parallel.h"
#include "tensor/ops_shape.h"
#include "train/cli/claims_output.h"
#include "train/cli/inpaint_eval_tables.h"
#include "train/cli/json.h"
#include "train/data/channel_match.h"
#include "train/data/dataset_io.h"
#include "train/eval/cleaner_eval.h"
#include "train/eval/inpaint_claims.h"
#include "train/eval/inpaint_eval.h"
#include "train/models/cleaner_training.h"
#include "train/models/inpaint_inputs.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

struct Row {
  std::string method, label;
  double thesis_mse;  // NaN: the thesis gives no figure for this row
  GapScore score;
};

// Seconds for the generator to fill `erased` of the whole sequence `s` in one pass (the
// thesis's "full-sequence CPU inference"), the best of three runs.
double full_sequence_seconds(InpaintGenerator& g, InpaintGuide guide, const Sequence& s, FrameGap erased,
                             const DistanceMap& controls) {
  NoGradGuard no_grad;
  const std::int64_t T = s.frames();
  const Batch b = make_batch({s}, std::vector<Window>{{0, 0}}, T);
  Tensor mask = Tensor::zeros({1, T, 1});
  for (std::int64_t t = erased.begin; t < erased.end; ++t) mask.data<float>()[t] = 1.0f;
  Generator gen(1);
  const InpaintInputs in = make_inpaint_inputs(guide, b, mask, controls, kInpaintFps, gen);
  double best = INFINITY;
  for (int run = 0; run < 3; ++run) {
    const auto start = std::chrono::steady_clock::now();
    g.forward(Var(in.masked), Var(in.mask), Var(in.noise), in.constraint.defined() ? Var(in.constraint) : Var());
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

// Table 6.3's rows: each gap's fill (and its real motion) fitted channel by channel, and the
// generator timed on the gap's whole sequence.
std::vector<EffortRow> effort_rows(InpaintGenerator& g, InpaintGuide guide, const std::vector<Sequence>& test,
                                   const std::vector<GapCase>& cases, const std::vector<Tensor>& fills,
                                   const std::vector<Tensor>& truth, const DistanceMap& controls) {
  std::vector<EffortRow> rows;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const GapCase& c = cases[i];
    const Sequence& s = test[c.window.sequence];
    const FrameGap in_sequence{c.window.start + c.gap.begin, c.window.start + c.gap.end};
    rows.push_back({s.id, in_sequence.begin, s.frames(), editing_effort(fills[i], c.gap),
                    editing_effort(truth[i], c.gap), full_sequence_seconds(g, guide, s, in_sequence, controls)});
  }
  return rows;
}

}  // namespace

void add_inpaint_eval_command(CLI::App& eval, InpaintEvalArgs& a) {
  CLI::App* cmd = eval.add_subcommand("inpaint", "Gap filling of the ch. 6 GAN against linear and cubic interpolation");
  cmd->add_option("--model", a.model, "The inpainting checkpoint (mograd train inpaint)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--data", a.data, "Dataset (.h5) whose test split is scored")->required()->check(CLI::ExistingFile);
  cmd->add_option("--group", a.group, "Score this sequence group (default speech; '' = all)");
  cmd->add_option("--gap", a.gap, "Frames erased per window, at 25 fps (default 75)")->check(positive_number());
  cmd->add_option("--cleaner", a.cleaner, "A ch. 4 cleaner (mograd train cleaner) scored on the same gaps from the noisy track")
      ->check(CLI::ExistingFile);
  cmd->add_option("--editing", a.editing,
                  "Table 6.4: a ch. 5 model (mograd train regressor) beside a --guide controls GAN")
      ->check(CLI::ExistingFile);
  cmd->add_option("--holden", a.holden, "Table 6.4: a ch. 5 Holden baseline (mograd train regressor --baseline holden)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", a.seed, "Seed of the gap placement and the generator's noise (default 7)")->check(non_negative_integer());
  cmd->add_flag("--json", a.json, "One JSON object per table row");
}

int run_inpaint_eval(const InpaintEvalArgs& a) {
  const Dataset ds = read_dataset(a.data);
  Generator gen(a.seed);
  InpaintNetworks nets = load_inpaint_networks(a.model, gen);
  const InpaintConfig& config = nets.config;
  const bool table_6_4 = !a.editing.empty() || !a.holden.empty();
  if (table_6_4 && config.guide != InpaintGuide::controls)
    fail("{}: Table 6.4 (--editing, --holden) needs a GAN trained with --guide controls, this one has {} guidance",
         a.model, inpaint_guide_name(config.guide));
  require_same_channels(config.channels, a.model, ds.channels, a.data);
  const std::vector<Sequence> test = inpaint_sequences(ds, "test", a.group);
  const std::int64_t frames = config.frames;
  const std::vector<GapCase> cases = place_gaps(test, frames, a.gap, a.seed);
  if (cases.empty())
    fail("{}: no test sequence of group '{}' holds a {}-frame gap and two kept frames either side at 25 fps", a.data,
         a.group, a.gap);
  std::optional<Rig> rig;
  if (ds.rig) rig = Rig::from_data(*ds.rig, ds.channels);
  DistanceMap controls;
  if (config.guide == InpaintGuide::controls) {
    if (!rig) fail("{}: controls guidance needs the dataset's rig", a.data);
    controls = rig->distance_map(kRoleControl);
  }

  // Every method's fill of every case, then the same scoring for all (the truth scored as
  // a fill gives real motion's rates and ratio 1).
  std::vector<Tensor> truth, linear, cubic;
  for (const GapCase& c : cases) {
    truth.push_back(window_truth(test, c, frames));
    linear.push_back(linear_gap_fill(truth.back(), c.gap));
    cubic.push_back(cubic_gap_fill(truth.back(), c.gap));
  }
  const std::vector<Tensor> gan = generator_gap_fills(*nets.gen, config.guide, test, cases, frames, controls, gen);
  const Rig* r = rig ? &*rig : nullptr;
  auto score = [&](const std::vector<Tensor>& fills) { return score_gap_fills(test, cases, fills, frames, r, kInpaintFps); };
  const std::string guide = inpaint_guide_name(config.guide);
  std::vector<Row> rows{
      {"truth", "Real motion", NAN, score(truth)},
      {"linear", "Linear interpolation", NAN, score(linear)},
      {"cubic", "Cubic (Hermite) interpolation", NAN, score(cubic)},
      // The thesis's one gap-filling figure is the noisy-guided GAN's.
      {"gan_" + guide, "GAN (" + guide + " guidance)", config.guide == InpaintGuide::noisy ? 0.013 : NAN, score(gan)}};

  // Each gap filled from a whole-sequence track (the cleaner's output, the noisy track), the
  // truth elsewhere.
  const auto fills_from = [&](const std::vector<Tensor>& tracks) {
    std::vector<Tensor> fills;
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const GapCase& c = cases[i];
      const Tensor source =  // the window's real frames (a short take's window is padded): the gap lies inside them
          tracks[c.window.sequence].narrow_rows(c.window.start, c.window.start + real_frames(test, c.window, frames));
      const std::int64_t C = source.shape()[1];
      Tensor fill = truth[i].clone();
      std::copy(source.data<float>() + c.gap.begin * C, source.data<float>() + c.gap.end * C,
                fill.data<float>() + c.gap.begin * C);
      fills.push_back(std::move(fill));
    }
    return fills;
  };
  // The noisy track copied into the gaps: a baseline of the noisy-guided GAN, which reads it,
  // and of the cleaner, which cleans it.
  std::optional<GapScore> noisy_score;
  if (config.guide == InpaintGuide::noisy || !a.cleaner.empty()) {
    std::vector<Tensor> noisy;
    for (const Sequence& s : test) {
      if (!s.noisy.defined()) fail("{}: test sequence '{}' has no noisy track", a.data, s.id);
      noisy.push_back(s.noisy);
    }
    noisy_score = score(fills_from(noisy));
    rows.push_back({"noisy", "Noisy track (raw)", NAN, *noisy_score});
  }
  std::optional<GapScore> cleaner_score;
  if (!a.cleaner.empty()) {
    // The cleaner sees the whole noisy sequence; its output replaces the truth in each gap.
    std::shared_ptr<Cleaner> cleaner = load_cleaner(a.cleaner, gen);
    require_same_channels(cleaner->config().channels, a.cleaner, ds.channels, a.data, "the cleaner");
    std::vector<Tensor> cleaned;
    for (const Sequence& s : test) cleaned.push_back(cleaner_method(*cleaner, true)(s));
    cleaner_score = score(fills_from(cleaned));
    rows.push_back({"cleaner_clip", "Ch. 4 cleaner + Clip (noisy)", 0.012, *cleaner_score});
  }

  if (!a.json) {
    fmt::print("\nTable 6.2  Filling {}-frame gaps ({} windows of {} frames, {} test sequences, 25 fps)\n", a.gap,
               cases.size(), frames, test.size());
    fmt::print("  {:<32} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}\n", "method", "thesis", "MSE", "vel ratio",
               "vel |log|", "acc ratio", "acc |log|", "blinks/min", "lips/min", "bilabials");
  }
  for (const Row& row : rows) {
    const GapScore& s = row.score;
    if (a.json) {
      fmt::print("{}\n", JsonLine()
                             .field("table", "6.2")
                             .field("method", row.method)
                             .field("mse", s.mse)
                             .field("thesis_mse", row.thesis_mse)
                             .field("velocity_ratio", s.velocity.mean)
                             .field("velocity_log_error", s.velocity.log_error)
                             .field("acceleration_ratio", s.acceleration.mean)
                             .field("acceleration_log_error", s.acceleration.log_error)
                             .field("blinks_per_minute", s.blinks_per_minute)
                             .field("lip_closures_per_minute", s.lip_closures_per_minute)
                             .field("bilabials", static_cast<long long>(s.bilabials))
                             .field("bilabial_closed_share", s.bilabial_share())
                             .str());
    } else {
      fmt::print("  {:<32} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}\n", row.label,
                 format_number(row.thesis_mse, 3), format_number(s.mse), format_number(s.velocity.mean, 3),
                 format_number(s.velocity.log_error, 3), format_number(s.acceleration.mean, 3),
                 format_number(s.acceleration.log_error, 3), format_number(s.blinks_per_minute, 1),
                 format_number(s.lip_closures_per_minute, 1),
                 s.bilabials ? fmt::format("{:.0f}% of {}", 100 * s.bilabial_share(), s.bilabials) : "-");
    }
  }

  print_effort_table("gan_" + guide, effort_rows(*nets.gen, config.guide, test, cases, gan, truth, controls), a.json);
  if (!a.json) fmt::print("  ({} thread(s))\n", num_threads());

  std::optional<ThesisClaim> controls_claim;
  if (table_6_4) {
    std::vector<std::string> editing;
    for (const std::string& path : {a.editing, a.holden})
      if (!path.empty()) editing.push_back(path);
    controls_claim = controls_table(*nets.gen, controls, editing, test, ds, a.data, a.seed, a.json);
  }

  std::vector<ThesisClaim> claims =
      inpaint_claims({rows[0].score, rows[1].score, rows[2].score, rows[3].score, cleaner_score, noisy_score}, config.guide);
  if (controls_claim) claims.push_back(*controls_claim);
  print_claims(claims, a.json,
               fmt::format("The thesis's claims on this data ({} guidance{})", guide,
                           config.guide == InpaintGuide::visemes ? "" : "; the bilabial claim needs a --guide visemes model"));
  return 0;
}

}  // namespace mograd
