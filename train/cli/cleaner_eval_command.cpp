#include "train/cli/cleaner_eval_command.h"

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <map>

#include "tensor/ops_elementwise.h"
#include "train/cli/claims_output.h"
#include "train/cli/json.h"
#include "train/cli/result_table.h"
#include "train/cli/output_path.h"
#include "train/data/channel_match.h"
#include "train/data/dataset_io.h"
#include "train/eval/cleaner_eval.h"
#include "train/eval/cleaner_plots.h"
#include "train/eval/smoothing.h"
#include "train/face/simulator.h"
#include "train/io/text_file.h"
#include "train/loop/memory_budget.h"
#include "train/loop/progress.h"
#include "train/models/cleaner_training.h"
#include "train/models/gbt.h"
#include "train/models/nonrecurrent.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

std::vector<CleanerMethod> smoothing_methods() {
  auto exp = [](double g) { return [g](const Sequence& s) { return exponential_smoothing(s.noisy, g); }; };
  auto gauss = [](double sigma) { return [sigma](const Sequence& s) { return gaussian_smoothing(s.noisy, sigma); }; };
  return {{"raw", "Raw input", "4.1", 0.0173, [](const Sequence& s) { return s.noisy; }},
          {"exp_0.3", "Exponential (γ: 0.3)", "4.1", 0.0170, exp(0.3)},
          {"exp_0.8", "Exponential (γ: 0.8)", "4.1", 0.0172, exp(0.8)},
          {"gauss_1", "Gaussian (σ: 1)", "4.1", 0.0170, gauss(1.0)},
          {"gauss_5", "Gaussian (σ: 5)", "4.1", 0.0167, gauss(5.0)}};
}

void print_method_table(const std::string& table, const std::string& title, const std::vector<MethodScore>& scores,
                        bool json) {
  ResultTable t(table, fmt::format("Table {}  {}", table, title),
                {{"method", ""}, {"", "method", -24}, {"thesis_mse", "thesis", 8, 4}, {"mse", "MSE"}, {"mae", "MAE"},
                 {"tpr", "blink TPR", 10, 3}, {"fpr", "blink FPR", 10, 4}, {"seconds", ""}});
  for (const MethodScore& s : scores) {
    const CleanerMethod& m = *s.method;
    if (m.table.find(table) != std::string::npos)
      t.add({m.name, m.label, m.thesis_mse, s.mse, s.mae, s.blinks.tpr(), s.blinks.fpr(), s.seconds});
  }
  t.print(json);
}

const MethodScore& score_of(const std::vector<MethodScore>& scores, const std::string& name) {
  for (const MethodScore& s : scores)
    if (s.method->name == name) return s;
  fail("[eval cleaner] no method '{}'", name);
}

constexpr double kDriftFps = 60.0;

// A long sequence of the synthetic corpus's kind (a new subject, the same tracker model).
Sequence drift_sequence(double minutes) {
  Generator gen(20210611);
  synth::SequenceSpec spec;
  spec.id = "drift";
  spec.subject = "drift_subject";
  spec.group = "performance";
  spec.fps = kDriftFps;
  spec.sentences = 0;
  spec.frames = std::llround(minutes * 60.0 * spec.fps);
  spec.store_visemes = false;
  return synth::simulate_sequence(standard_rig(), synth::sample_subject_style(gen), spec, gen.next_u64());
}

std::string baseline_log(const std::string& baseline) {
  return std::filesystem::path(baseline).replace_extension(".log.csv").string();
}

std::string beside(const std::string& model, const std::string& suffix) {
  const std::string stem = model.size() > 3 && model.ends_with(".h5") ? model.substr(0, model.size() - 3) : model;
  return stem + suffix;
}

// A baseline loaded from its file beside the model, or trained on the train/val splits and
// saved there (so a second evaluation does not train it again), with its per-epoch log
// beside it as every training's (<file stem>.log.csv, the columns of train/loop/training_run.h;
// GBT's "epochs" are its boosting rounds), so `mograd plot --log` and the report draw it.
// The files a baseline trained beside `model` is saved to: the model and its log.
std::vector<std::string> baseline_files(const std::string& model) {
  std::vector<std::string> files;
  for (const char* suffix : {".fc.h5", ".gbt.json"}) {
    files.push_back(beside(model, suffix));
    files.push_back(baseline_log(files.back()));
  }
  return files;
}

template <class Baseline, class Options>
Baseline trained_baseline(const std::string& path, const char* name, const Dataset& ds, const std::string& group,
                          bool retrain, Options options) {
  if (!retrain && std::filesystem::exists(path)) return Baseline::load(path);
  Progress progress;
  progress.line(fmt::format("training the {} baseline (saved to {})", name, path));
  std::string log = "epoch,seconds,train_loss,val_loss,best\n";
  Baseline b = Baseline::train(cleaner_sequences(ds, "train", group), cleaner_sequences(ds, "val", group), options,
                               [&](const BaselineProgress& p) {
                                 progress.update(fmt::format("{}: {}/{}  train {:.5g}  val {:.5g}  {}", name, p.step,
                                                             p.steps, p.train_loss, p.val_loss,
                                                             format_duration(p.seconds)));
                                 log += fmt::format("{},{:.3f},{:.9g},{:.9g},{}\n", p.step, p.seconds, p.train_loss,
                                                    p.val_loss, p.best ? 1 : 0);
                               });
  b.save(path);
  write_text_atomically(baseline_log(path), log);
  return b;
}

// The claims Tables 4.1/4.2 and the blink closures support.
void table_claims(const std::vector<MethodScore>& scores, bool has_rig, std::vector<ThesisClaim>& claims) {
  const MethodScore& ours = score_of(scores, "ours");
  const MethodScore& ours_clip = score_of(scores, "ours_clip");
  const MethodScore* best_baseline = nullptr;
  const MethodScore* best_smoothing = nullptr;
  for (const MethodScore& s : scores) {
    if (s.method->name.rfind("ours", 0) == 0) continue;
    if (!best_baseline || s.mse < best_baseline->mse) best_baseline = &s;
    const bool smoothing = s.method->name.rfind("exp_", 0) == 0 || s.method->name.rfind("gauss_", 0) == 0;
    if (smoothing && (!best_smoothing || s.mse < best_smoothing->mse)) best_smoothing = &s;
  }
  claims.push_back({"ours beats every baseline in MSE", ours.mse < best_baseline->mse,
                    fmt::format("ours {} vs best baseline {} {}", format_number(ours.mse), best_baseline->method->name,
                                format_number(best_baseline->mse))});
  // Clipping can only lower the error (the truth is in [0, 1]), so the claim of Table 4.2 is
  // that the clipped cleaner beats every (clipped) baseline: a smoothed track stays in
  // [0, 1], and FC and GBT are scored clipped.
  claims.push_back({"ours + clip beats every baseline in MSE", ours_clip.mse < best_baseline->mse,
                    fmt::format("ours + clip {} vs best baseline {} {}", format_number(ours_clip.mse), best_baseline->method->name,
                                format_number(best_baseline->mse))});
  if (has_rig)
    // "Regain their depth": more closed frames found than the best smoothing finds, and at
    // least half of them (a TPR of a few per cent above a smoothing's zero is no blink).
    claims.push_back({"blinks regain their depth (closure TPR above the best smoothing's, and >= 0.5)",
                      ours.blinks.tpr() > best_smoothing->blinks.tpr() && ours.blinks.tpr() >= 0.5,
                      fmt::format("ours {} vs {} {}, raw {}", format_number(ours.blinks.tpr(), 3),
                                  best_smoothing->method->name, format_number(best_smoothing->blinks.tpr(), 3),
                                  format_number(score_of(scores, "raw").blinks.tpr(), 3))});

}

// Error per frame rate: one model, the same content at 30, 60 and 120 fps.
void frame_rate_section(Cleaner& model, const std::vector<Sequence>& test, bool json, std::vector<ThesisClaim>& claims) {
  const std::vector<RateScore> rates = score_frame_rates(model, test, {30.0, 60.0, 120.0});
  ResultTable t("fps", "Error per frame rate (the highest-rate test sequences resampled; one model)",
                {{"method", ""}, {"fps", "fps", 5, 0}, {"mse", "ours"}, {"raw_mse", "raw"}, {"frames", "frames", 8}});
  // The gain over the raw input at each rate: the cleaner must help at every rate, about
  // equally (frame-rate independence), which the identity fails and a constant error passes not.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const RateScore& r : rates) {
    const double gain = 1.0 - r.mse / r.raw_mse;
    lo = std::min(lo, gain);
    hi = std::max(hi, gain);
    t.add({"ours", r.fps, r.mse, r.raw_mse, static_cast<long long>(r.frames)});
  }
  t.print(json);
  claims.push_back({"ours beats raw by >= 10 % at each of 30, 60 and 120 fps, the gains within 25 % of each other",
                    lo >= 0.10 && hi / lo - 1.0 < 0.25,
                    fmt::format("gains {:.1f} % to {:.1f} %", 100.0 * lo, 100.0 * hi)});

}

// One row of the ablation table: a model, the window it was trained on, its scores.
struct AblationRow {
  std::string name;
  CleanerConfig config;
  double window_s;  // NaN when the checkpoint does not say
  double mse, mae;
  DriftScore drift;
  bool main;  // the model under evaluation (the others are --ablation)
};

// The window at which the variants are compared: one at which the ablations hold all four
// variants of the main model's output form, the nearest to 2 s (the thesis's best is
// ≥ 1.7 s); NaN when there is none, and then the main model stands for the full variant.
double comparison_window(const std::vector<AblationRow>& rows, CleanerOutput form) {
  std::map<double, int> variants_at;  // window → variants seen (a bit each)
  for (const AblationRow& r : rows)
    if (!r.main && r.config.output == form && std::isfinite(r.window_s))
      variants_at[r.window_s] |= 1 << static_cast<int>(r.config.variant);
  double best = NAN;
  for (const auto& [w, seen] : variants_at)
    if (seen == 0b1111 && (std::isnan(best) || std::abs(w - 2.0) < std::abs(best - 2.0))) best = w;
  return best;
}

// The thesis's claims on the variants, judged against each other (Fig. 4.7, 4.8).
void variant_claims(const std::vector<AblationRow>& rows, const Cleaner& model, bool drift_measured,
                    std::vector<ThesisClaim>& claims) {
  const CleanerOutput form = model.config().output;
  const double window = comparison_window(rows, form);
  auto row_of = [&](CleanerVariant v) -> const AblationRow* {
    for (const AblationRow& r : rows)
      if (r.config.variant == v && r.config.output == form &&
          (std::isfinite(window) ? !r.main && r.window_s == window : true))
        return &r;
    return nullptr;
  };
  auto mse_of = [&](CleanerVariant v) { return row_of(v) ? row_of(v)->mse : NAN; };
  const std::string at = std::isfinite(window) ? fmt::format(" at {} s windows", window) : "";
  if (rows.size() >= 4) {
    const double full = mse_of(CleanerVariant::full), nl = mse_of(CleanerVariant::no_loop),
                 nc = mse_of(CleanerVariant::no_corrective), nn = mse_of(CleanerVariant::no_loop_no_corrective);
    // "Matters most" by a margin: variants equal up to rounding rank no way.
    claims.push_back({"ablations rank as Fig. 4.7 (full best, the loop matters most)",
                      full <= std::min({nl, nc, nn}) * 1.02 && nl > 1.02 * nc,
                      fmt::format("full {}, no_corrective {}, no_loop {}, neither {}{}", format_number(full), format_number(nc),
                                  format_number(nl), format_number(nn), at)});
  }
  // Fig. 4.8 judged by the variants against each other: the open loop (no loop, no
  // corrective input) integrates blindly and should drift where the full model does not.
  // And the full model must clean that last minute (>= 5 % better than raw): a loop that
  // only keeps an untrained network near its input prevents nothing worth the name.
  const AblationRow* open_loop = row_of(CleanerVariant::no_loop_no_corrective);
  const AblationRow* full_row = row_of(CleanerVariant::full);
  if (drift_measured && open_loop && full_row) {
    const DriftScore& full = full_row->drift;
    claims.push_back({"the loop prevents drift (the open loop's last minute grows >= 20 % more than the full model's, "
                      "whose last minute is >= 5 % better than raw's)",
                      open_loop->drift.ratio() > 1.2 * full.ratio() && full.last_mse < 0.95 * full.raw_last_mse,
                      fmt::format("drift ratio: open loop {:.3f}, full {:.3f}; full's last minute {} vs raw {}{}",
                                  open_loop->drift.ratio(), full.ratio(), format_number(full.last_mse), format_number(full.raw_last_mse),
                                  at)});
  }
}

// Drift on a long sequence, and the ablations (Fig. 4.7, 4.8): every --ablation model with
// the window it was trained on, so that a sweep of windows is Fig. 4.7a/b's curves.
void ablation_section(const CleanerEvalArgs& a, const TrainedCleaner& evaluated, const MethodScore& ours,
                      const std::vector<TrainedCleaner>& ablations, const Dataset& ds,
                      const std::vector<Sequence>& test, std::vector<ThesisClaim>& claims) {
  Cleaner& model = *evaluated.model;
  const bool synthetic_rig = ds.channels == standard_rig().channel_names();
  std::optional<Sequence> long_seq;
  if (a.drift_minutes > 0 && synthetic_rig) long_seq = drift_sequence(a.drift_minutes);
  auto drift_of = [&](Cleaner& m) { return long_seq ? measure_drift(m, *long_seq) : DriftScore{0, NAN, NAN}; };
  std::vector<AblationRow> rows{{model.config().form_name(), model.config(), evaluated.window_s, ours.mse, ours.mae,
                                 drift_of(model), true}};
  for (const TrainedCleaner& m : ablations) {
    CleanerMethod method{"x", "x", "", NAN, cleaner_method(*m.model, false)};
    const MethodScore s = score_methods(test, {method}, nullptr).front();
    rows.push_back({m.model->config().form_name(), m.model->config(), m.window_s, s.mse, s.mae, drift_of(*m.model), false});
  }
  ResultTable t("4.7",
                fmt::format("Ablations (Fig. 4.7) and drift (Fig. 4.8: MSE of the last minute / the first, {} min sequence{})",
                            a.drift_minutes,
                            long_seq ? "" : a.drift_minutes > 0 ? ": skipped, not the synthetic rig" : ": skipped"),
                {{"method", "variant", -32}, {"window_s", "window", 8, 1}, {"mse", "MSE"}, {"mae", "MAE"},
                 {"drift", "drift", 8, 3}, {"drift_minutes", ""}});
  for (const AblationRow& r : rows)
    t.add({r.main ? r.name + " (evaluated model)" : r.name, r.window_s, r.mse, r.mae, r.drift.ratio(), r.drift.minutes});
  t.print(a.json);
  if (long_seq)
    // Bounded error alone is no merit (the identity does not drift); the last minute must
    // still be cleaned better than the raw input, by a margin a rounding cannot give.
    claims.push_back({"no drift (last minute within 20 % of the first, and >= 5 % better than raw's)",
                      rows.front().drift.ratio() <= 1.2 &&
                          rows.front().drift.last_mse < 0.95 * rows.front().drift.raw_last_mse,
                      fmt::format("ratio {:.3f} over {:.0f} minutes; last minute {} vs raw {}", rows.front().drift.ratio(),
                                  rows.front().drift.minutes, format_number(rows.front().drift.last_mse),
                                  format_number(rows.front().drift.raw_last_mse))});
  variant_claims(rows, model, long_seq.has_value(), claims);
  if (!a.plots.empty()) {
    std::vector<WindowPoint> points;
    for (const AblationRow& r : rows)
      if (!r.main && r.config.output == model.config().output)
        points.push_back({cleaner_variant_name(r.config.variant), r.window_s, r.mse, r.mae});
    const std::string file = write_window_plot(a.plots, points);
    if (!file.empty() && !a.json) fmt::print("wrote {}\n", file);
  }
}

}  // namespace

void add_cleaner_eval_command(CLI::App& eval, CleanerEvalArgs& a) {
  CLI::App* cmd = eval.add_subcommand("cleaner", "Tables 4.1/4.2, blinks, frame rates, drift and ablations of the ch. 4 cleaner");
  cmd->add_option("--model", a.model, "The cleaner checkpoint (mograd train cleaner)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--data", a.data, "Dataset (.h5) whose test split is scored")->required()->check(CLI::ExistingFile);
  cmd->add_option("--group", a.group, "Score this sequence group when the data has it (default performance; '' = all)");
  cmd->add_option("--ablation", a.ablations, "A checkpoint trained with --variant (repeat for each ablation)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--drift-minutes", a.drift_minutes, "Length of the drift sequence in minutes (default 10; at least 2; 0 = skip)")
      ->check(non_negative_number());
  cmd->add_option("--plots", a.plots, "Write curves like Fig. 4.3-4.5 (SVG) into this directory");
  cmd->add_flag("--no-baselines", a.no_baselines, "Leave out the FC and GBT baselines of Table 4.2");
  cmd->add_flag("--retrain-baselines", a.retrain_baselines,
                "Train FC and GBT again (default: reuse <model>.fc.h5 and <model>.gbt.json when present)");
  cmd->add_flag("--json", a.json, "One JSON object per table row");
  refuse_outputs_over_inputs(cmd, {{"--model", baseline_files, false}, {"--plots", cleaner_plot_files, false}},
                             {"--data", "--ablation"});
}

int run_cleaner_eval(const CleanerEvalArgs& a) {
  if (a.drift_minutes > 0 && a.drift_minutes < 2)
    fail("--drift-minutes must be 0 (no drift test) or at least 2 (its first and last minutes are compared), got {}",
         a.drift_minutes);
  // Measured: 28 bytes a frame and channel (the sequence's tracks, the cleaned copy and the
  // model's per-frame inputs), rounded up.
  constexpr double kDriftBytesPerFrameChannel = 32;
  require_memory_for("--drift-minutes", a.drift_minutes,
                     60.0 * kDriftFps * static_cast<double>(standard_rig().num_channels()) * kDriftBytesPerFrameChannel,
                     "the drift sequence and its cleaning");
  const Dataset ds = read_dataset(a.data);
  Generator gen(1);
  const TrainedCleaner evaluated = load_trained_cleaner(a.model, gen);
  const std::shared_ptr<Cleaner>& model = evaluated.model;
  require_same_channels(model->config().channels, a.model, ds.channels, a.data);
  std::vector<TrainedCleaner> ablations;
  for (const std::string& path : a.ablations) {
    ablations.push_back(load_trained_cleaner(path, gen));
    require_same_channels(ablations.back().model->config().channels, path, ds.channels, a.data);
  }
  const std::vector<Sequence> test = cleaner_sequences(ds, "test", a.group);
  if (test.empty()) fail("{}: no test sequences with a noisy track", a.data);
  std::optional<Rig> rig;
  if (ds.rig) rig = Rig::from_data(*ds.rig, ds.channels);
  std::int64_t frames = 0;
  for (const Sequence& s : test) frames += s.frames();

  std::vector<CleanerMethod> methods = smoothing_methods();
  std::optional<FcBaseline> fc;
  std::optional<GbtBaseline> gbt;
  if (!a.no_baselines) {
    fc = trained_baseline<FcBaseline>(beside(a.model, ".fc.h5"), "FC", ds, a.group, a.retrain_baselines, FcOptions{});
    gbt = trained_baseline<GbtBaseline>(beside(a.model, ".gbt.json"), "GBT", ds, a.group, a.retrain_baselines,
                                        GbtOptions{});
    methods.push_back({"gbt_clip", "GBT + Clip", "4.2", 0.0451, [&](const Sequence& s) { return clip_unit(gbt->clean(s)); }});
    methods.push_back({"fc_clip", "FC + Clip", "4.2", 0.0462, [&](const Sequence& s) { return clip_unit(fc->clean(s)); }});
  }
  methods.push_back({"ours", "Ours", "4.1 4.2", 0.0140, cleaner_method(*model, false)});
  methods.push_back({"ours_clip", "Ours + Clip", "4.2", 0.012, cleaner_method(*model, true)});
  // mograd's own row: the same model streaming bf16 weights (`mograd clean --bf16`).
  methods.push_back({"ours_bf16", "Ours, bf16 weights", "4.1", NAN, cleaner_method(*model, false, WeightFormat::bf16)});
  // A full model of the other output form among the ablations gets its own Table 4.1 row
  // (the thesis's derivative output beside mograd's anchored one, or the other way round).
  for (const TrainedCleaner& m : ablations) {
    const CleanerConfig& c = m.model->config();
    if (c.variant != CleanerVariant::full || c.output == model->config().output) continue;
    const std::string form = cleaner_output_name(c.output);
    methods.push_back({"ours_" + form, fmt::format("Ours, {} output", form), "4.1", NAN, cleaner_method(*m.model, false)});
  }
  const std::vector<MethodScore> scores = score_methods(test, methods, rig ? &*rig : nullptr);
  const std::string where = fmt::format("{} test sequences, {} frames", test.size(), frames);
  print_method_table("4.1", "Comparison with exponential and Gaussian smoothing (MSE; " + where + ")", scores, a.json);
  print_method_table("4.2", "Comparison with non-recurrent methods (MSE; " + where + ")", scores, a.json);

  std::vector<ThesisClaim> claims;
  table_claims(scores, rig.has_value(), claims);
  frame_rate_section(*model, test, a.json, claims);
  ablation_section(a, evaluated, score_of(scores, "ours"), ablations, ds, test, claims);
  if (!a.plots.empty()) {
    const std::vector<std::string> files = write_cleaner_plots(a.plots, test, *model, ds.channels);
    if (!a.json)
      for (const std::string& f : files) fmt::print("wrote {}\n", f);
  }

  print_claims(claims, a.json, "The thesis's claims on this data");
  return 0;
}

}  // namespace mograd
