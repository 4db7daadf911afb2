#include "train/cli/repro_command.h"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fmt/format.h>
#include <unistd.h>

#include "tensor/error.h"
#include "tensor/parallel.h"
#include "train/cli/cleaner_eval_command.h"
#include "train/cli/cleaner_train_command.h"
#include "train/cli/inpaint_command.h"
#include "train/cli/inpaint_eval_command.h"
#include "train/cli/inpaint_train_command.h"
#include "train/cli/regressor_eval_command.h"
#include "train/cli/regressor_train_command.h"
#include "train/cli/repro_budget.h"
#include "train/cli/repro_steps.h"
#include "train/cli/synth_command.h"
#include "train/data/dataset_io.h"
#include "train/io/text_file.h"
#include "train/loop/ranks.h"
#include "train/loop/training_run.h"
#include "train/report/report_sections.h"
#include "train/report/text_file.h"

namespace mograd {
namespace fs = std::filesystem;
namespace {

constexpr std::int64_t kFillMaskBegin = 40, kFillMaskEnd = 115;

// Synthesis (unless --data); the cleaner, its 4 variants at each window, its anchored twin,
// the editing system on mograd's β and on the thesis's, Holden, 3 GANs, the visemes GAN
// on the thesis's loss weights and the unguided GAN; 8 evaluations; 2 drawn fills;
// leave-one-subject-out.
int steps_after_data(const ReproBudget& budget) { return 1 + 4 * static_cast<int>(budget.windows.size()) + 1 + 3 + 5 + 8 + 2 + 1; }

// §5.3's weight of the L2 penalty on the kernels; mograd's default is 1e-5 (docs/editing.md).
const std::vector<std::string> kThesisBeta = {"--beta", "1"};
constexpr const char* kThesisBetaEditing = "editing_thesis_beta.h5";

// §6.2.4's loss weights, where mograd's defaults depart from them (docs/inpainting.md):
// L_G's adversarial term at 1, α_gt on the kept frames, the critic on distances in cm, and
// §6.2's generator and L_G: the whole fill from zeros in the gaps, absolute errors, no L_marg.
const std::vector<std::string> kThesisGanWeights = {"--w-adv", "1", "--alpha-on-kept", "--no-fit-distance-scale",
                                                    "--feat-loss", "absolute", "--fill", "whole", "--w-marg", "0"};
constexpr const char* kThesisWeightsGan = "gan_visemes_thesis_weights.h5";

std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The thesis's chapter 4 corpus: its performance captures, the only takes it had a tracker's
// output of (its speech corpus has none). `train cleaner` alone trains on every take with a
// noisy track, which a synthetic corpus gives its speech too.
const std::vector<std::string> kThesisCleanerCorpus = {"--group", "performance"};

// The takes a GAN trains and is scored on: the thesis trains its noisy-guided GAN on the
// performance corpus, the cleaner's (§6.3.1); the others on speech, the commands' default.
std::vector<std::string> group_of(const std::string& guide) {
  if (guide == "noisy") return kThesisCleanerCorpus;
  return {};
}

// The SVG files an evaluation wrote into `dir`, by name.
std::vector<report::Figure> svg_files(const fs::path& dir, const std::string& what) {
  std::vector<report::Figure> figures;
  if (!fs::is_directory(dir)) return figures;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".svg") figures.push_back({what + ": " + e.path().filename().string(), e.path().string()});
  std::sort(figures.begin(), figures.end(), [](const auto& a, const auto& b) { return a.svg_path < b.svg_path; });
  return figures;
}

// Every training's per-epoch log under the models' folder (chapter 5's stages keep theirs
// in <model>.runs/).
std::vector<report::Figure> training_logs(const fs::path& models) {
  std::vector<report::Figure> logs;
  for (const auto& e : fs::recursive_directory_iterator(models)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 8 && name.ends_with(".log.csv"))
      logs.push_back({fs::relative(e.path(), models).string(), e.path().string()});
  }
  std::sort(logs.begin(), logs.end(), [](const auto& a, const auto& b) { return a.svg_path < b.svg_path; });
  return logs;
}

// The first test take of group speech long enough for a 75-frame gap 40 frames in (the gap
// the evaluations erase), or "" when the data has none.
std::string take_for_a_fill(const std::string& data) {
  for (const Sequence& s : read_dataset(data).sequences)
    if (s.split == "test" && s.group == "speech" && s.frames() >= kFillMaskEnd + 40) return s.id;
  return {};
}

auto add_train_cleaner = [](CLI::App& app, CleanerTrainArgs& a) { add_cleaner_train_command(app, a); };
auto add_train_regressor = [](CLI::App& app, RegressorTrainArgs& a) { add_regressor_train_command(app, a); };
auto add_train_inpaint = [](CLI::App& app, InpaintTrainArgs& a) { add_inpaint_train_command(app, a); };
auto add_eval_cleaner = [](CLI::App& app, CleanerEvalArgs& a) { add_cleaner_eval_command(app, a); };
auto add_eval_regressor = [](CLI::App& app, RegressorEvalArgs& a) { add_regressor_eval_command(app, a); };
auto add_eval_inpaint = [](CLI::App& app, InpaintEvalArgs& a) { add_inpaint_eval_command(app, a); };

void print_summary(const report::ReproResults& r, const fs::path& report_path) {
  const std::vector<report::Claim> claims = report::all_claims(r);
  int holding = 0;
  fmt::print("\nThe thesis's claims on this run:\n");
  for (const report::Claim& c : claims) {
    holding += c.holds;
    fmt::print("  [{}] {}\n", c.holds ? "holds" : "does not hold", c.what);
  }
  double total = 0;
  for (const report::Step& s : r.steps) total += s.seconds;
  fmt::print("{} of {} claims hold ({} budget, {:.1f} minutes).\nReport: {}\n", holding, claims.size(), r.budget,
             total / 60, report_path.string());
}

}  // namespace

void add_repro_command(CLI::App& app, ReproArgs& a) {
  CLI::App* cmd = app.add_subcommand("repro", "Reproduce the thesis: synthesise, train the three models, evaluate, "
                                              "write DIR/report.html");
  CLI::Option* quick = cmd->add_flag("--quick", a.quick, "The demo corpus and minutes-long trainings (default; ~15 min)");
  cmd->add_flag("--full", a.full, "The thesis-sized corpus and its training budgets (hours; docs/reproducing.md)")->excludes(quick);
  cmd->add_option("--data", a.data, "Use this dataset (.h5) instead of synthesising one")->check(CLI::ExistingFile);
  cmd->add_option("--out", a.out, "Directory for the corpus, models, logs, figures and report.html (default repro)");
  cmd->add_flag("--resume", a.resume,
                "Continue a stopped run in the same --out: finished steps are not run again, a stopped training "
                "continues from its last checkpoint");
  cmd->add_option("--budget", a.budget, "quick, full or tiny (the tests' seconds-long budget)")->group("");
}

namespace {

// Where one run's files go and what its steps share.
struct ReproPaths {
  fs::path out, models, figures;
  std::string data;                  // the corpus every step reads
  std::vector<std::string> on_data;  // "--data <corpus>"
  std::string model(const std::string& name) const { return (models / name).string(); }
  std::string figure(const std::string& name) const { return (figures / name).string(); }
};

// The corpus: synthesised with the budget's preset, unless --data gave one.
void corpus_step(const ReproArgs& a, const ReproBudget& budget, ReproPaths& p, StepRunner& steps, report::ReproResults& r) {
  p.data = a.data;
  if (p.data.empty()) {
    p.data = (p.out / fmt::format("{}.h5", budget.preset)).string();
    steps.run<SynthArgs>(fmt::format("synthesise the {} corpus", budget.preset), "",
                         {"synth", "--preset", budget.preset, "--out", p.data},
                         [](CLI::App& app, SynthArgs& s) { add_synth_command(app, s); }, run_synth);
    r.data = fmt::format("synthetic, preset {} (seed 1)", budget.preset);
  } else {
    r.data = p.data;
  }
  p.on_data = {"--data", p.data};
}

// Every model of the three chapters; returns the cleaner ablations' `--ablation` words.
std::vector<std::string> training_steps(const ReproBudget& budget, const ReproPaths& p, StepRunner& steps) {
  // A cleaner training on the thesis's corpus: `train cleaner --group performance OPTIONS --out
  // OUT --data D BUDGET`, resumable from OUT's last checkpoint.
  const auto train_cleaner = [&](const std::string& what, const std::vector<std::string>& options, const std::string& out,
                                 const std::vector<std::string>& budget_words) {
    steps.run<CleanerTrainArgs>(what, "train",
                                concat(concat(concat(concat({"cleaner"}, kThesisCleanerCorpus), options),
                                              concat({"--out", out}, p.on_data)),
                                       budget_words),
                                add_train_cleaner, run_cleaner_train, TrainingRun::last_path(out));
  };
  train_cleaner("train the ch. 4 cleaner", {}, p.model("cleaner.h5"), budget.cleaner);
  // Fig. 4.7's sweep: the four variants, the full one included, trained alike at each window.
  std::vector<std::string> ablations;
  for (const std::string& window : budget.windows)
    for (const char* variant : {"full", "no_loop", "no_corrective", "no_loop_no_corrective"}) {
      const std::string path = p.model(fmt::format("cleaner_{}_{}s.h5", variant, window));
      train_cleaner(fmt::format("train the cleaner variant {} on {} s windows", variant, window),
                    {"--variant", variant, "--window", window}, path, budget.cleaner_ablation);
      ablations.insert(ablations.end(), {"--ablation", path});
    }
  // mograd's anchored output beside the thesis's, on the same budget: a row of Table 4.1 and
  // of the ablation table.
  const std::string anchored = p.model("cleaner_anchored.h5");
  train_cleaner("train the cleaner, anchored output (mograd's)", {"--output", "anchored"}, anchored, budget.cleaner);
  ablations.insert(ablations.end(), {"--ablation", anchored});
  steps.run<RegressorTrainArgs>("train the ch. 5 regressor + autoencoder", "train",
                                concat(concat({"regressor", "--out", p.model("editing.h5")}, p.on_data), budget.regressor),
                                add_train_regressor, run_regressor_train, p.model("editing.runs"));
  steps.run<RegressorTrainArgs>(
      "train the ch. 5 regressor + autoencoder, the thesis's β = 1", "train",
      concat(concat(concat({"regressor", "--out", p.model(kThesisBetaEditing)}, kThesisBeta), p.on_data), budget.regressor),
      add_train_regressor, run_regressor_train, p.model("editing_thesis_beta.runs"));
  steps.run<RegressorTrainArgs>(
      "train the Holden et al. 2016 baseline", "train",
      concat(concat({"regressor", "--baseline", "holden", "--out", p.model("holden.h5")}, p.on_data), budget.holden),
      add_train_regressor, run_regressor_train, p.model("holden.runs"));
  for (const char* guide : {"visemes", "noisy", "controls"}) {
    const std::string path = p.model(fmt::format("gan_{}.h5", guide));
    steps.run<InpaintTrainArgs>(fmt::format("train the ch. 6 GAN, {} guidance", guide), "train",
                                concat(concat(concat({"inpaint", "--guide", guide, "--out", path}, group_of(guide)), p.on_data),
                                       budget.gan),
                                add_train_inpaint, run_inpaint_train, TrainingRun::last_path(path));
  }
  // The visemes GAN again on the thesis's own loss weights: its rows beside mograd's.
  const std::string thesis_gan = p.model(kThesisWeightsGan);
  steps.run<InpaintTrainArgs>(
      "train the ch. 6 GAN, visemes guidance, the thesis's loss weights", "train",
      concat(concat(concat({"inpaint", "--guide", "visemes", "--out", thesis_gan}, kThesisGanWeights), p.on_data), budget.gan),
      add_train_inpaint, run_inpaint_train, TrainingRun::last_path(thesis_gan));
  // Occlusion, Table 6.3's unguided row: the gap filled from its context alone.
  const std::string unguided = p.model("gan_none.h5");
  steps.run<InpaintTrainArgs>("train the ch. 6 GAN, no guidance (occlusion)", "train",
                              concat(concat({"inpaint", "--guide", "none", "--out", unguided}, p.on_data), budget.gan),
                              add_train_inpaint, run_inpaint_train, TrainingRun::last_path(unguided));
  return ablations;
}

// The evaluations, their rows kept for the report.
void evaluation_steps(const ReproBudget& budget, const ReproPaths& p, const std::vector<std::string>& ablations,
                      StepRunner& steps, report::ReproResults& r) {
  const std::string cleaner_plots = p.figure("cleaner"), fig5_10 = p.figure("fig5_10.svg"), fig5_8 = p.figure("fig5_8.svg");
  auto rows = [&](const std::string& text, const char* step) { return report::parse_json_rows(text, step); };
  r.cleaner = rows(steps.run<CleanerEvalArgs>("evaluate the cleaners (Tables 4.1, 4.2, Fig. 4.7)", "eval",
                                              concat(concat({"cleaner", "--model", p.model("cleaner.h5"), "--plots",
                                                             cleaner_plots, "--json"},
                                                            concat(p.on_data, ablations)),
                                                     budget.cleaner_eval),
                                              add_eval_cleaner, run_cleaner_eval),
                   "eval cleaner");
  r.regressor = rows(steps.run<RegressorEvalArgs>("evaluate the editing system (Table 5.1)", "eval",
                                                  concat({"regressor", "--model", p.model("editing.h5"), "--holden",
                                                          p.model("holden.h5"), "--svg", fig5_10, "--lip-svg", fig5_8, "--json"},
                                                         p.on_data),
                                                  add_eval_regressor, run_regressor_eval),
                     "eval regressor");
  r.regressor_thesis_beta =
      rows(steps.run<RegressorEvalArgs>("evaluate the editing system, the thesis's β = 1 (Table 5.1)", "eval",
                                        concat({"regressor", "--model", p.model(kThesisBetaEditing), "--json"}, p.on_data),
                                        add_eval_regressor, run_regressor_eval),
           "eval regressor");
  auto eval_gan = [&](const char* name, std::vector<std::string> words) {
    return rows(steps.run<InpaintEvalArgs>(name, "eval", concat(concat(concat(std::move(words), p.on_data), budget.gan_eval),
                                                                {"--json"}),
                                           add_eval_inpaint, run_inpaint_eval),
                "eval inpaint");
  };
  r.gan_visemes = eval_gan("evaluate the visemes GAN (gaps, Table 6.3)", {"inpaint", "--model", p.model("gan_visemes.h5")});
  r.gan_visemes_thesis_weights = eval_gan("evaluate the visemes GAN, the thesis's loss weights",
                                          {"inpaint", "--model", p.model(kThesisWeightsGan)});
  r.gan_noisy = eval_gan("evaluate the noisy GAN beside the cleaner (gaps and whole takes, §6.3.3.2)",
                         concat({"inpaint", "--model", p.model("gan_noisy.h5"), "--cleaner", p.model("cleaner.h5"),
                                 "--whole-takes"},
                                group_of("noisy")));
  r.gan_controls = eval_gan("evaluate the controls GAN (Table 6.4)",
                            {"inpaint", "--model", p.model("gan_controls.h5"), "--editing", p.model("editing.h5"),
                             "--holden", p.model("holden.h5")});
  r.gan_none = eval_gan("evaluate the unguided GAN (occlusion, Table 6.3)", {"inpaint", "--model", p.model("gan_none.h5")});
}

// A gap filled by two of the GANs, drawn against linear interpolation (mograd inpaint --plot).
void fill_figure_steps(const ReproPaths& p, StepRunner& steps, report::ReproResults& r) {
  const std::string take = take_for_a_fill(p.data);
  for (const char* guide : {"visemes", "noisy"}) {
    const std::string name = fmt::format("draw a gap filled by the {} GAN", guide);
    if (take.empty()) {
      steps.skip(name, fmt::format("no speech test take of {} frames", kFillMaskEnd + 40));
      continue;
    }
    const std::string stem = p.figure(fmt::format("fill_{}", guide));
    steps.run<InpaintArgs>(name, "",
                           {"inpaint", "--model", p.model(fmt::format("gan_{}.h5", guide)), "--in", p.data, "--seq", take,
                            "--mask", fmt::format("{}:{}", kFillMaskBegin, kFillMaskEnd), "--out",
                            p.model(fmt::format("fill_{}.h5", guide)), "--plot", stem + ".svg"},
                           [](CLI::App& app, InpaintArgs& i) { add_inpaint_command(app, i); }, run_inpaint);
    r.figures_ch6.push_back({fmt::format("{}: frames {} to {} erased and filled by the {}-guided GAN, beside linear "
                                         "interpolation (mograd inpaint --plot)",
                                         take, kFillMaskBegin, kFillMaskEnd, guide),
                             stem + ".svg"});
  }
}

// Chapter 5's protocol, leave-one-subject-out, on the thesis's β: both systems trained once
// per held-out subject (as many folds as the budget gives) inside the evaluation.
void loso_step(const ReproBudget& budget, const ReproPaths& p, StepRunner& steps, report::ReproResults& r) {
  r.regressor_loso = report::parse_json_rows(
      steps.run<RegressorEvalArgs>(
          "evaluate the editing systems leave-one-subject-out, the thesis's β = 1 (Table 5.1 over folds)", "eval",
          concat(concat(concat({"regressor", "--work", p.model("loso"), "--json"}, kThesisBeta), p.on_data), budget.loso),
          add_eval_regressor, run_regressor_eval),
      "eval regressor");
}

void write_report(const ReproPaths& p, report::ReproResults& r) {
  r.figures_ch4 = svg_files(p.figure("cleaner"), "Fig. 4.3-4.5 (cleaner curves)");
  r.figures_ch5 = {{"Fig. 5.8: the inner-lip distance of held-out takes from their own controls, beside Holden et al. 2016",
                    p.figure("fig5_8.svg")},
                   {"Fig. 5.10: closure TPR / FPR against the threshold", p.figure("fig5_10.svg")}};
  r.training_logs = training_logs(p.models);
  const fs::path report_path = p.out / "report.html";
  const report::RenderedReport rendered = report::render_report(r);
  write_text_atomically((p.out / "report.md").string(), rendered.markdown);
  write_text_atomically(report_path.string(), rendered.html);
  print_summary(r, report_path);
}

// One walk through the steps (train/cli/repro_steps.h's StepPass); the share pass stops after
// the last step, the others write the report.
int repro_pass(const ReproArgs& a, StepPass pass, const std::string& run_id, RankHeartbeat* heartbeat = nullptr) {
  const ReproBudget budget = repro_budget(!a.budget.empty() ? a.budget : a.full ? "full" : "quick");
  ReproPaths p{.out = a.out, .models = fs::path(a.out) / "models", .figures = fs::path(a.out) / "figures", .data = {}, .on_data = {}};
  fs::create_directories(p.models);
  fs::create_directories(p.figures);

  report::ReproResults r;
  r.budget = budget.name;
  r.machine = report::describe_machine();
  StepRunner steps(p.out, steps_after_data(budget) + (a.data.empty() ? 1 : 0), a.resume, r, pass, run_id, heartbeat);
  fmt::print("mograd repro ({} budget) into {}, {} thread(s){}\n", budget.name, p.out.string(), num_threads(),
             a.resume ? ", resuming" : "");
  corpus_step(a, budget, p, steps, r);
  const std::vector<std::string> ablations = training_steps(budget, p, steps);
  evaluation_steps(budget, p, ablations, steps, r);
  fill_figure_steps(p, steps, r);
  loso_step(budget, p, steps, r);
  if (pass == StepPass::share) return 0;  // rank 0's gather pass writes the report
  write_report(p, r);
  return 0;
}

}  // namespace

int run_repro(const ReproArgs& a) {
  if (ranks().size() == 1) return repro_pass(a, StepPass::alone, "");
  // Work-parallel over the job's ranks; the claims of this run are named after rank 0's
  // process and clock, so that those a stopped run left behind claim nothing.
  const std::string mine = fmt::format("{}-{}", ::getpid(), std::time(nullptr));
  const auto all = ranks().all_gather(std::as_bytes(std::span(mine.data(), mine.size())), "the run's name");
  const std::string run_id(reinterpret_cast<const char*>(all.at(0).data()), all.at(0).size());
  {
    // The ranks' liveness, beside the steps' logs (DIR is one directory for every rank).
    RankHeartbeat heartbeat(fs::path(a.out) / "logs", run_id);
    repro_pass(a, StepPass::share, run_id, &heartbeat);
    wait_for_every_rank(ranks(), "the end of the steps", &heartbeat);
  }
  return ranks().is_root() ? repro_pass(a, StepPass::gather, run_id) : 0;
}

}  // namespace mograd
