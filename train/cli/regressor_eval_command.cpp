#include "train/cli/regressor_eval_command.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <optional>
#include <tuple>

#include "tensor/error.h"
#include "train/cli/claims_output.h"
#include "train/cli/output_path.h"
#include "train/cli/regressor_train_command.h"
#include "train/cli/result_table.h"
#include "train/cli/unseen_model.h"
#include "train/data/dataset_io.h"
#include "train/data/windows.h"
#include "train/io/checkpoint.h"
#include "train/eval/editing_claims.h"
#include "train/eval/editing_eval.h"
#include "train/eval/svg_plot.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

// Table 5.1 of the thesis: MSE lower face / eyelids.
std::optional<double> thesis_mse(EditingMethod m, FaceGroup g) {
  if (g == FaceGroup::upper_face) return std::nullopt;
  const bool lower = g == FaceGroup::lower_face;
  switch (m) {
    case EditingMethod::regressor: return lower ? 0.0028 : 0.0064;
    case EditingMethod::holden: return lower ? 0.004 : 0.009;
    case EditingMethod::ours: return lower ? 0.0082 : 0.0086;
  }
  return std::nullopt;
}

const char* method_label(EditingMethod m) {
  switch (m) {
    case EditingMethod::regressor: return "regressor only";
    case EditingMethod::holden: return "Holden et al. 2016";
    case EditingMethod::ours: return "our system";
  }
  return "?";
}

// A scored method of Table 5.1: the networks' methods, then the mean pose beside them.
struct ScoredMethod {
  std::string name, label;
  const EditingScore* score;
  std::optional<EditingMethod> method;  // none: the mean pose, which the thesis has no row of
  double thesis(FaceGroup g) const { return method ? thesis_mse(*method, g).value_or(NAN) : NAN; }
};

std::vector<ScoredMethod> scored_methods(const EditingReport& r) {
  std::vector<ScoredMethod> out;
  for (const auto& [m, s] : r.methods) out.push_back({editing_method_name(m), method_label(m), &s, m});
  out.push_back({"mean_pose", "mean pose (mograd's)", &r.mean_pose, std::nullopt});
  return out;
}

// Table 5.1 (Table 5.1 of the thesis beside), a row per method and face group.
ResultTable mse_table(const EditingReport& r) {
  ResultTable t("5.1", "Table 5.1: MSE on the held-out takes (thesis beside)",
                {{"method", ""}, {"", "method", -20}, {"group", "group", -11}, {"mse", "MSE", 9, 5},
                 {"thesis_mse", "thesis", 8, 4}, {"frames", ""}});
  for (const ScoredMethod& m : scored_methods(r))
    for (std::size_t g = 0; g < r.layout.groups.size(); ++g) {
      const FaceGroup group = r.layout.groups[g].group;
      t.add({m.name, m.label, face_group_name(group), m.score->mse(g), m.thesis(group), static_cast<long long>(r.frames)});
    }
  return t;
}

// Fig. 5.10's closures, a row per method, closure and threshold: every threshold (the
// figure's curves), or only the default ones (lip contact, eyelid closed).
ResultTable closure_table(const EditingReport& r, bool every_threshold) {
  ResultTable t("5.10", "Fig. 5.10 at the default thresholds: TPR / FPR of closures",
                {{"method", ""}, {"", "method", -20}, {"closure", "closure", -8}, {"threshold", "< cm", 6, 3},
                 {"tpr", "TPR", 7, 3}, {"fpr", "FPR", 8, 4}});
  const std::size_t lip = nearest_threshold(r.thresholds, kLipContactCm), lid = nearest_threshold(r.thresholds, kEyelidClosedCm);
  for (const auto& [m, s] : r.methods)
    for (const auto& [name, counts, default_index] :
         {std::tuple{"mouth", &s.mouth, lip}, std::tuple{"eyelid", &s.eyelid, lid}})
      for (std::size_t i = 0; i < r.thresholds.size(); ++i)
        if (every_threshold || i == default_index)
          t.add({editing_method_name(m), method_label(m), name, r.thresholds[i], (*counts)[i].tpr(), (*counts)[i].fpr()});
  return t;
}

// Mouth closures kept by the length of the closure, a row per method and length: whether a
// method loses the short ones (the thesis's over-smoothing) or the data has few of them.
ResultTable closure_length_table(const EditingReport& r) {
  ResultTable t("5.10-length",
                fmt::format("Mouth closures (lips below {} cm) kept, by the closure's length in frames", kClosureLengthThresholdCm),
                {{"method", ""}, {"", "method", -20}, {"frames_from", ""}, {"frames_to", ""}, {"", "length", -7},
                 {"closed_frames", "closed frames", 13}, {"tpr", "TPR", 7, 3}});
  for (const auto& [m, s] : r.methods)
    for (std::size_t k = 0; k < s.mouth_by_length.size(); ++k) {
      const std::int64_t from = kClosureLengths[k];
      const bool last = k + 1 == kClosureLengthBuckets;
      const ResultTable::Cell to = last ? ResultTable::Cell(std::monostate{}) : ResultTable::Cell(static_cast<long long>(kClosureLengths[k + 1] - 1));
      t.add({editing_method_name(m), method_label(m), static_cast<long long>(from), to,
             last ? fmt::format("{}+", from) : fmt::format("{}-{}", from, kClosureLengths[k + 1] - 1),
             static_cast<long long>(s.mouth_by_length[k].positives()), s.mouth_by_length[k].tpr()});
    }
  return t;
}

// The robustness test, a row per method and scenario.
ResultTable robustness_table(const EditingReport& r) {
  ResultTable t("robustness",
                "Robustness: share of implausible output frames (out of range / lips crossed / lids crossed)",
                {{"method", ""}, {"", "method", -20}, {"scenario", "scenario", -16}, {"implausible", "implausible", 11, 3},
                 {"frames", "frames", 7}, {"out_of_range", "out of range", 12}, {"lips_crossed", "lips crossed", 12},
                 {"lids_crossed", "lids crossed", 12}});
  for (const auto& [m, s] : r.methods)
    for (const auto& [scenario, p] : s.robustness)
      t.add({editing_method_name(m), method_label(m), scenario, p.share(), static_cast<long long>(p.frames),
             static_cast<long long>(p.out_of_range), static_cast<long long>(p.lips_crossed),
             static_cast<long long>(p.lids_crossed)});
  return t;
}

// Leave-one-subject-out: the report of each fold, by its held-out subject.
struct Fold {
  std::string subject;
  EditingReport report;
};

// Table 5.1 fold by fold, a row per fold, method and face group.
ResultTable fold_table(const std::vector<Fold>& folds) {
  ResultTable t("5.1-fold", "Table 5.1 per leave-one-subject-out fold",
                {{"method", ""}, {"", "method", -20}, {"group", "group", -11}, {"subject", "held out", -12},
                 {"mse", "MSE", 9, 5}, {"frames", "frames", 7}});
  for (const Fold& f : folds)
    for (const ScoredMethod& m : scored_methods(f.report))
      for (std::size_t g = 0; g < f.report.layout.groups.size(); ++g)
        t.add({m.name, m.label, face_group_name(f.report.layout.groups[g].group), f.subject, m.score->mse(g),
               static_cast<long long>(f.report.frames)});
  return t;
}

// Table 5.1 over the folds: each method and group's MSE as the mean over the folds and its
// standard deviation between them (n − 1), the thesis beside.
ResultTable fold_spread_table(const std::vector<Fold>& folds) {
  std::vector<std::string> held_out;
  for (const Fold& f : folds) held_out.push_back(f.subject);
  ResultTable t("5.1-loso",
                fmt::format("Table 5.1 over {} leave-one-subject-out folds (held out: {}): MSE mean and std over the folds",
                            folds.size(), fmt::join(held_out, ", ")),
                {{"method", ""}, {"", "method", -20}, {"group", "group", -11}, {"mse_mean", "mean", 9, 5},
                 {"mse_std", "std", 9, 5}, {"folds", "folds", 5}, {"thesis_mse", "thesis", 8, 4}});
  const EditingReport& first = folds.front().report;
  const std::vector<ScoredMethod> methods = scored_methods(first);
  for (std::size_t k = 0; k < methods.size(); ++k)
    for (std::size_t g = 0; g < first.layout.groups.size(); ++g) {
      std::vector<double> mse;
      for (const Fold& f : folds) mse.push_back(scored_methods(f.report).at(k).score->mse(g));
      double mean = 0, var = 0;
      for (double v : mse) mean += v / static_cast<double>(mse.size());
      for (double v : mse) var += (v - mean) * (v - mean);
      const double std = mse.size() > 1 ? std::sqrt(var / static_cast<double>(mse.size() - 1)) : NAN;
      const FaceGroup group = first.layout.groups[g].group;
      t.add({methods[k].name, methods[k].label, face_group_name(group), mean, std, static_cast<long long>(mse.size()),
             methods[k].thesis(group)});
    }
  return t;
}

// --json: every threshold of Fig. 5.10; the text: the default thresholds.
void print_tables(const EditingReport& r, bool json) {
  if (!json) fmt::print("held out: {} ({} takes, {} frames)\n", fmt::join(r.subjects, ", "), r.takes, r.frames);
  mse_table(r).print(json);
  closure_table(r, json).print(json);
  closure_length_table(r).print(json);
  robustness_table(r).print(json);
}

std::vector<std::string> config_list(const Checkpoint& c, const std::string& key) {
  std::vector<std::string> out;
  const auto it = c.config.find(key);
  if (it == c.config.end()) return out;
  std::string item;
  for (char ch : it->second + ",")
    if (ch == ',') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += ch;
    }
  return out;
}

EditingReport evaluate_models(const RegressorEvalArgs& a, const Dataset& ds) {
  const Checkpoint ours_file = load_checkpoint(a.model, kRegressorModel);
  auto ours = EditingSystem::from_checkpoint(ours_file, a.model);
  std::vector<std::string> subjects = a.subjects.empty() ? config_list(ours_file, "heldout") : parse_holdout(a.subjects, ds, a.train.group);
  if (subjects.empty()) fail("{}: the model held out no subject, so there is nothing unseen to test on; pass --subjects", a.model);
  const std::vector<Sequence> takes = with_subjects(group_sequences(ds, a.train.group), subjects, true);
  if (takes.empty()) fail("{}: no '{}' takes of {}", a.data, a.train.group, fmt::join(subjects, ", "));
  // Every model scored must not have seen the subjects it is scored on, Holden's included.
  const std::string purpose = "eval regressor scores models on subjects they held out (mograd train regressor --holdout)";
  require_held_out(ours_file, a.model, takes, a.data, purpose);
  std::unique_ptr<EditingSystem> holden;
  if (!a.holden.empty()) {
    const Checkpoint holden_file = load_checkpoint(a.holden, kRegressorModel);
    require_held_out(holden_file, a.holden, takes, a.data, purpose);
    holden = EditingSystem::from_checkpoint(holden_file, a.holden);
  }
  std::vector<EditingSystem*> systems{ours.get()};
  if (holden) systems.push_back(holden.get());
  return evaluate_editing(systems, takes, a.train.seed);
}

// Leave-one-subject-out over K subjects spread over the sorted list: per fold, both systems
// trained on every other subject within the budget, each checked to have held the fold's
// subject out, then tested on it.
std::vector<Fold> evaluate_loso(const RegressorEvalArgs& a, const Dataset& ds) {
  const std::vector<Sequence> all = group_sequences(ds, a.train.group);
  const std::vector<std::string> names = subjects(all);
  if (a.loso > static_cast<int>(names.size())) fail("--loso {}: the data has only {} subjects", a.loso, names.size());
  const bool temporary = a.work.empty();
  const std::string work = temporary ? (std::filesystem::temp_directory_path() / fmt::format("mograd_loso_{}", ::getpid())).string() : a.work;
  std::filesystem::create_directories(work);
  std::vector<Fold> folds;
  for (int k = 0; k < a.loso; ++k) {
    const std::string& subject = names[static_cast<std::size_t>((k + 0.5) * names.size() / a.loso)];
    const std::vector<Sequence> takes = with_subjects(all, {subject}, true);
    std::vector<std::unique_ptr<EditingSystem>> trained;
    for (EditingArchitecture arch : {EditingArchitecture::ours, EditingArchitecture::holden}) {
      RegressorTrainOptions o = a.train;
      o.architecture.system = arch;
      o.heldout = {subject};
      o.budget_seconds = a.minutes * 60.0;
      o.quiet = true;
      o.out = fmt::format("{}/{}_{}.h5", work, subject, arch == EditingArchitecture::ours ? "ours" : "holden");
      if (!a.json) fmt::print("fold {}/{}: holding out {}, training {}\n", k + 1, a.loso, subject, o.out);
      std::fflush(stdout);
      trained.push_back(train_editing_system(ds, o));
      require_held_out(load_checkpoint(o.out, kRegressorModel), o.out, takes,
                       a.data, "every fold's models are scored on the subject that fold held out");
    }
    folds.push_back({subject, evaluate_editing({trained[0].get(), trained[1].get()}, takes, a.train.seed)});
  }
  if (temporary) std::filesystem::remove_all(work);
  return folds;
}

}  // namespace

void add_regressor_eval_command(CLI::App& eval, RegressorEvalArgs& a) {
  CLI::App* cmd = eval.add_subcommand("regressor", "Table 5.1, Fig. 5.10 and the robustness test of chapter 5 on held-out subjects");
  cmd->add_option("--data", a.data, "Dataset (.h5) with a rig")->required()->check(CLI::ExistingFile);
  cmd->add_option("--model", a.model, "A model of `mograd train regressor` (tested on the subjects it held out)")->check(CLI::ExistingFile);
  cmd->add_option("--holden", a.holden, "A baseline of `mograd train regressor --baseline holden`, for its row")->check(CLI::ExistingFile);
  cmd->add_option("--subjects", a.subjects, "Test on these subjects instead (comma-separated)");
  cmd->add_option("--loso", a.loso, "Leave-one-subject-out: train both systems for K held-out subjects, pool the results")
      ->check(integer_in(1, 10000));
  cmd->add_option("--minutes", a.minutes, "--loso: time budget of each training (per fold and system)")->check(non_negative_number());
  cmd->add_option("--epochs", a.train.epochs, fmt::format("--loso: epochs per stage (default {})", a.train.epochs))->check(positive_integer());
  cmd->add_option("--beta", a.train.beta, fmt::format("--loso: weight of the L2 penalty on the kernels (default {:g})", a.train.beta))
      ->check(non_negative_number());
  cmd->add_option("--widths", a.train.architecture.widths, "--loso: the U-Net's widths per level (default 32,64,128)")
      ->delimiter(',')
      ->check(positive_integer());
  cmd->add_option("--work", a.work, "--loso: keep the folds' models in this folder (default: a temporary one)");
  cmd->add_option("--group", a.train.group, "The sequences to test (and, with --loso, train) on (default speech)");
  cmd->add_option("--svg", a.svg, "Write Fig. 5.10 (closure TPR / FPR against the threshold) to this SVG file")->check(in_existing_directory());
  cmd->add_option("--lip-svg", a.lip_svg,
                  fmt::format("Write Fig. 5.8 (the inner-lip distance of the first {} held-out takes over time: the "
                              "truth and every method) to this SVG file",
                              kLipCurveTakes))->check(in_existing_directory());
  cmd->add_option("--seed", a.train.seed, "Seed of the robustness test's noise and of --loso's trainings (default 1)")->check(non_negative_integer());
  cmd->add_flag("--json", a.json, "One JSON object per row: table 5.1, 5.10 and robustness");
  refuse_outputs_over_inputs(cmd, {{"--svg"}, {"--lip-svg"}}, {"--data", "--model", "--holden"});
}

int run_regressor_eval(RegressorEvalArgs a) {
  if (a.model.empty() == (a.loso == 0)) fail("give either --model (and --holden) or --loso K");
  const Dataset ds = read_dataset(a.data);
  std::vector<Fold> folds;
  if (a.loso) folds = evaluate_loso(a, ds);
  // Leave-one-subject-out: the folds pooled (every held-out take at once), then fold by fold.
  EditingReport report = folds.empty() ? evaluate_models(a, ds) : folds.front().report;
  for (std::size_t f = 1; f < folds.size(); ++f) report.add(folds[f].report);
  print_tables(report, a.json);
  if (!folds.empty()) {
    fold_table(folds).print(a.json);
    fold_spread_table(folds).print(a.json);
  }
  print_claims(editing_claims(report), a.json, "The thesis's claims on this data");
  if (!a.svg.empty()) {
    svg::write_svg_file(a.svg, closure_figure_svg(report));
    if (!a.json) fmt::print("\n{}: Fig. 5.10\n", a.svg);
  }
  if (!a.lip_svg.empty()) {
    svg::write_svg_file(a.lip_svg, lip_curves_figure_svg(report));
    if (!a.json) fmt::print("{}: Fig. 5.8\n", a.lip_svg);
  }
  return 0;
}

}  // namespace mograd
