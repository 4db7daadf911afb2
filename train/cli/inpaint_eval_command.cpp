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
#include "train/cli/inpaint_whole_takes.h"
#include "train/cli/result_table.h"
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
  Generator gen(1);
  const InpaintInputs in = whole_sequence_inputs(guide, s, erased, controls, gen);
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
  cmd->add_option("--gaps-per-window", a.gaps_per_window,
                  "Gaps placed in each test window, each filled on its own (default 1; more give the blink and closure "
                  "rates in the gaps a smaller sampling error)")
      ->check(positive_number());
  cmd->add_option("--cleaner", a.cleaner, "A ch. 4 cleaner (mograd train cleaner) scored on the same gaps from the noisy track")
      ->check(CLI::ExistingFile);
  cmd->add_option("--editing", a.editing,
                  "Table 6.4: a ch. 5 model (mograd train regressor) beside a --guide controls GAN")
      ->check(CLI::ExistingFile);
  cmd->add_option("--holden", a.holden, "Table 6.4: a ch. 5 Holden baseline (mograd train regressor --baseline holden)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", a.seed, "Seed of the gap placement and the generator's noise (default 7)")->check(non_negative_integer());
  cmd->add_flag("--whole-takes", a.whole_takes,
                "Noisy guidance, as §6.3.3.2: also every test take erased whole and regenerated, beside --cleaner and the "
                "noisy track");
  cmd->add_flag("--json", a.json, "One JSON object per table row");
}

namespace {

// What every table is scored on: the model, the test sequences and the gaps placed in them.
struct EvalSetup {
  Dataset ds;
  InpaintNetworks nets;
  std::vector<Sequence> test;    // at 25 fps (inpaint_sequences)
  std::vector<Sequence> native;  // the same takes at their own rate
  std::vector<GapCase> cases;
  std::optional<Rig> rig;
  DistanceMap controls;  // the controls guidance's distances (empty for other guidance)
};

EvalSetup load_eval_setup(const InpaintEvalArgs& a, bool table_6_4, Generator& gen) {
  EvalSetup e{.ds = read_dataset(a.data), .nets = load_inpaint_networks(a.model, gen), .test = {}, .native = {}, .cases = {}, .rig = {}, .controls = {}};
  const InpaintConfig& config = e.nets.config;
  if (table_6_4 && config.guide != InpaintGuide::controls)
    fail("{}: Table 6.4 (--editing, --holden) needs a GAN trained with --guide controls, this one has {} guidance",
         a.model, inpaint_guide_name(config.guide));
  require_same_channels(config.channels, a.model, e.ds.channels, a.data);
  e.test = inpaint_sequences(e.ds, "test", a.group);
  e.native = split_sequences(e.ds, "test", a.group);
  e.cases = place_gaps(e.test, config.frames, a.gap, a.seed, a.gaps_per_window);
  if (e.cases.empty())
    fail("{}: no test sequence of group '{}' holds a {}-frame gap and two kept frames either side at 25 fps", a.data,
         a.group, a.gap);
  if (e.ds.rig) e.rig = Rig::from_data(*e.ds.rig, e.ds.channels);
  if (config.guide == InpaintGuide::controls) {
    if (!e.rig) fail("{}: controls guidance needs the dataset's rig", a.data);
    e.controls = e.rig->distance_map(kRoleControl);
  }
  return e;
}

// Each gap filled from a whole-sequence track (the cleaner's output, the noisy track), the
// truth elsewhere.
std::vector<Tensor> fills_from(const EvalSetup& e, const std::vector<Tensor>& truth, const std::vector<Tensor>& tracks) {
  std::vector<Tensor> fills;
  for (std::size_t i = 0; i < e.cases.size(); ++i) {
    const GapCase& c = e.cases[i];
    const Tensor source =  // the window's real frames (a short take's window is padded): the gap lies inside them
        tracks[c.window.sequence].narrow_rows(c.window.start,
                                              c.window.start + real_frames(e.test, c.window, e.nets.config.frames));
    const std::int64_t C = source.shape()[1];
    Tensor fill = truth[i].clone();
    std::copy(source.data<float>() + c.gap.begin * C, source.data<float>() + c.gap.end * C,
              fill.data<float>() + c.gap.begin * C);
    fills.push_back(std::move(fill));
  }
  return fills;
}

// The gap-filling table's rows and its scores of the two baselines that read a whole track (the noisy
// track copied into the gaps, and the ch. 4 cleaner's output), which the claims compare with.
struct GapRows {
  std::vector<Row> rows;  // truth, linear, cubic, the GAN, then linear + real detail and the track baselines
  std::vector<Tensor> truth, gan, linear;
  std::vector<Tensor> gan_other_draw;  // the GAN's fills from other noise (its diversity)
  std::optional<GapScore> noisy, cleaner;
};

GapRows gap_rows(const InpaintEvalArgs& a, EvalSetup& e, Generator& gen) {
  const InpaintConfig& config = e.nets.config;
  const std::int64_t frames = config.frames;
  // Every method's fill of every case, then the same scoring for all (the truth scored as
  // a fill gives real motion's rates and ratio 1).
  GapRows g;
  std::vector<Tensor> cubic;
  for (const GapCase& c : e.cases) {
    g.truth.push_back(window_truth(e.test, c, frames));
    g.linear.push_back(linear_gap_fill(g.truth.back(), c.gap));
    cubic.push_back(cubic_gap_fill(g.truth.back(), c.gap));
  }
  g.gan = generator_gap_fills(*e.nets.gen, config.guide, e.test, e.cases, frames, e.controls, gen);
  Generator other_draw(a.seed + 1);
  g.gan_other_draw = generator_gap_fills(*e.nets.gen, config.guide, e.test, e.cases, frames, e.controls, other_draw);
  const Rig* r = e.rig ? &*e.rig : nullptr;
  auto score = [&](const std::vector<Tensor>& fills) { return score_gap_fills(e.test, e.cases, fills, frames, r, kInpaintFps); };
  const std::string guide = inpaint_guide_name(config.guide);
  g.rows = {{"truth", "Real motion", NAN, score(g.truth)},
            {"linear", "Linear interpolation", NAN, score(g.linear)},
            {"cubic", "Cubic (Hermite) interpolation", NAN, score(cubic)},
            // The thesis's one gap-filling figure is the noisy-guided GAN's.
            {"gan_" + guide, "GAN (" + guide + " guidance)", config.guide == InpaintGuide::noisy ? 0.013 : NAN, score(g.gan)}};
  // Not a baseline of the claims but their scale: real motion's life, placed blind.
  const std::vector<Tensor> real_detail =
      real_detail_gap_fills(inpaint_sequences(e.ds, "train", a.group), e.cases, g.truth, a.seed);
  if (!real_detail.empty())
    g.rows.push_back({"linear_plus_real_detail", "Linear + real detail (train)", NAN, score(real_detail)});
  // The noisy track copied into the gaps: a baseline of the noisy-guided GAN, which reads it,
  // and of the cleaner, which cleans it.
  if (config.guide == InpaintGuide::noisy || !a.cleaner.empty()) {
    std::vector<Tensor> noisy;
    for (const Sequence& s : e.test) {
      if (!s.noisy.defined()) fail("{}: test sequence '{}' has no noisy track", a.data, s.id);
      noisy.push_back(s.noisy);
    }
    g.noisy = score(fills_from(e, g.truth, noisy));
    g.rows.push_back({"noisy", "Noisy track (raw)", NAN, *g.noisy});
  }
  if (!a.cleaner.empty()) {
    // The cleaner sees the whole noisy sequence at its own rate; its output replaces the truth
    // in each gap.
    std::shared_ptr<Cleaner> cleaner = load_cleaner(a.cleaner, gen);
    require_same_channels(cleaner->config().channels, a.cleaner, e.ds.channels, a.data, "the cleaner");
    std::vector<Tensor> cleaned;
    for (const Sequence& s : e.native) cleaned.push_back(cleaned_at_inpaint_rate(*cleaner, s));
    g.cleaner = score(fills_from(e, g.truth, cleaned));
    g.rows.push_back({"cleaner_clip", "Ch. 4 cleaner + Clip (noisy)", 0.012, *g.cleaner});
  }
  return g;
}

void print_gap_table(const InpaintEvalArgs& a, const EvalSetup& e, const std::vector<Row>& rows) {
  // Not a table of the thesis's (its Table 6.2 is the animators' timing): its gap MSE is §6.3's.
  ResultTable table("gaps",
                    fmt::format("Gap filling: {}-frame gaps ({} in {} windows of {} frames, {} test sequences, 25 fps)",
                                a.gap, e.cases.size(), e.cases.size() / a.gaps_per_window, e.nets.config.frames,
                                e.test.size()),
                    {{"method", ""},
                     {"", "method", -32},
                     {"thesis_mse", "thesis", 7, 3},
                     {"mse", "MSE"},
                     {"velocity_ratio", "vel ratio", 9, 3},
                     {"velocity_log_error", "vel |log|", 9, 3},
                     {"acceleration_ratio", "acc ratio", 9, 3},
                     {"acceleration_log_error", "acc |log|", 9, 3},
                     {"blinks_per_minute", "blinks/min", 9, 1},
                     {"lip_closures_per_minute", "lips/min", 9, 1},
                     {"bilabials", ""},
                     {"bilabial_closed_share", ""},
                     {"", "bilabials", 10}});
  for (const Row& row : rows) {
    const GapScore& s = row.score;
    table.add({row.method, row.label, row.thesis_mse, s.mse, s.velocity.mean, s.velocity.log_error, s.acceleration.mean,
               s.acceleration.log_error, s.blinks_per_minute, s.lip_closures_per_minute, static_cast<long long>(s.bilabials),
               s.bilabial_share(),
               s.bilabials ? fmt::format("{:.0f}% of {}", 100 * s.bilabial_share(), s.bilabials) : std::string("-")});
  }
  table.print(a.json);
}

// Two noise draws of the GAN against each other, on the scale of real motion's departure
// from linear interpolation in the same gaps.
void print_diversity(const InpaintEvalArgs& a, const EvalSetup& e, const GapRows& g, const std::string& method) {
  const double draws = mean_gap_difference(e.cases, g.gan, g.gan_other_draw);
  const double real = mean_gap_difference(e.cases, g.truth, g.linear);
  ResultTable table("diversity",
                    "Diversity: the GAN's fills of the same gaps from two noise draws (mean |difference| over the gaps' "
                    "frames and channels), beside real motion's departure from linear interpolation",
                    {{"method", "method", -16}, {"draws_difference", "draws differ", 12, 4},
                     {"truth_from_linear", "truth vs linear", 15, 4}, {"ratio", "ratio", 7, 3}});
  table.add({method, draws, real, real > 0 ? draws / real : NAN});
  table.print(a.json);
  if (!a.json && e.nets.config.guide == InpaintGuide::keyframes)
    fmt::print("  (keyframes guidance: the two draws also place different keyframes)\n");
}

}  // namespace

int run_inpaint_eval(const InpaintEvalArgs& a) {
  Generator gen(a.seed);
  const bool table_6_4 = !a.editing.empty() || !a.holden.empty();
  EvalSetup e = load_eval_setup(a, table_6_4, gen);
  const InpaintConfig& config = e.nets.config;
  const std::string guide = inpaint_guide_name(config.guide);
  const GapRows g = gap_rows(a, e, gen);
  print_gap_table(a, e, g.rows);
  print_diversity(a, e, g, "gan_" + guide);

  print_effort_table("gan_" + guide, effort_rows(*e.nets.gen, config.guide, e.test, e.cases, g.gan, g.truth, e.controls), a.json);
  if (!a.json) fmt::print("  ({} thread(s))\n", num_threads());

  std::optional<ThesisClaim> controls_claim;
  if (table_6_4) {
    std::vector<std::string> editing;
    for (const std::string& path : {a.editing, a.holden})
      if (!path.empty()) editing.push_back(path);
    controls_claim = controls_table(*e.nets.gen, e.controls, editing, e.test, e.ds, a.data, a.seed, a.json);
  }

  std::vector<ThesisClaim> claims =
      inpaint_claims({g.rows[0].score, g.rows[1].score, g.rows[2].score, g.rows[3].score, g.cleaner, g.noisy}, config.guide);
  if (controls_claim) claims.push_back(*controls_claim);
  if (a.whole_takes) {
    if (config.guide != InpaintGuide::noisy)
      fail("{}: --whole-takes compares a noisy-guided GAN with the cleaner; this one has {} guidance", a.model, guide);
    std::shared_ptr<Cleaner> cleaner = a.cleaner.empty() ? nullptr : load_cleaner(a.cleaner, gen);
    const WholeTakeScores whole = score_whole_takes(*e.nets.gen, config.guide, e.native, e.test, cleaner.get(), e.controls, gen);
    print_whole_take_table(whole, config.guide, a.json);
    if (cleaner) claims.push_back(whole_take_claim(whole));
  }
  print_claims(claims, a.json,
               fmt::format("The thesis's claims on this data ({} guidance{})", guide,
                           config.guide == InpaintGuide::visemes ? "" : "; the bilabial claim needs a --guide visemes model"));
  return 0;
}

}  // namespace mograd
