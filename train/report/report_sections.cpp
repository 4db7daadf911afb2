#include "train/report/report_sections.h"

#include <fmt/format.h>

#include "train/report/html_report.h"
#include "train/report/row_tables.h"
#include "train/report/training_curves.h"
#include "train/report/text_file.h"

namespace mograd::report {
namespace {

void add_table(HtmlReport& h, const std::string& caption, const std::vector<JsonRow>& rows,
               const std::vector<std::string>& leave_out = {}) {
  if (rows.empty()) {
    h.paragraph(caption + ": no rows (the evaluation did not produce this table on this run).");
    return;
  }
  h.table(table_from_rows(caption, rows, leave_out));
}

void add_figures(HtmlReport& h, const std::vector<Figure>& figures) {
  for (const Figure& f : figures) h.figure(f.caption, read_text_file(f.svg_path));
}

// Table 6.3's summary rows (one per GAN), without the per-gap rows.
std::vector<JsonRow> table_6_3_means(const ReproResults& r) {
  std::vector<JsonRow> rows;
  for (const auto* eval : {&r.gan_none, &r.gan_visemes, &r.gan_noisy, &r.gan_controls})
    for (const JsonRow& row : rows_of(*eval, "6.3", "sequence", "mean")) rows.push_back(row);
  return rows;
}

// The three GANs' evaluations make some of the same claims; each says which GAN it is about.
std::vector<Claim> chapter6_claims(const ReproResults& r) {
  std::vector<Claim> claims;
  for (const auto& [rows, guide] :
       {std::pair{&r.gan_visemes_thesis_weights, "visemes guidance, the thesis's loss weights"},
        std::pair{&r.gan_visemes, "visemes guidance"}, std::pair{&r.gan_noisy, "noisy guidance"},
        std::pair{&r.gan_controls, "controls guidance"}, std::pair{&r.gan_none, "no guidance (occlusion)"}})
    for (const Claim& c : claims_from_rows(*rows, fmt::format("{}: ", guide))) claims.push_back(c);
  return claims;
}

// The editing system's claims on both β, each saying which.
std::vector<Claim> chapter5_claims(const ReproResults& r) {
  std::vector<Claim> claims = claims_from_rows(r.regressor_loso, "leave-one-subject-out, the thesis's β = 1: ");
  for (const Claim& c : claims_from_rows(r.regressor_thesis_beta, "the thesis's β = 1: ")) claims.push_back(c);
  for (const Claim& c : claims_from_rows(r.regressor, "mograd's β = 1e-5: ")) claims.push_back(c);
  return claims;
}

void overview(HtmlReport& h, const ReproResults& r) {
  const Machine& m = r.machine;
  h.paragraph(fmt::format("Budget: {}. Corpus: {}. Machine: {}, {} cores, {} thread(s) used. Date: {}. mograd commit: {}.",
                          r.budget, r.data, m.cpu, m.cores, m.threads, m.date_utc, m.commit));
  h.paragraph("Every number below was measured by the steps listed here, except the columns headed 'thesis', which are the "
              "thesis's own figures as the evaluations print them. Each chapter's claims are marked holds / does "
              "not hold on this run's data; a small budget trains every model briefly, so claims that need "
              "well-trained models may not hold at --quick.");
  Table steps{"The steps and the time each took", {"step", "seconds", "equivalent command"}, {}};
  double total = 0;
  std::size_t earlier = 0;
  for (const Step& s : r.steps) {
    steps.rows.push_back({s.how.empty() ? s.name : fmt::format("{} ({})", s.name, s.how),
                          fmt::format("{:.1f}", s.seconds), s.command});
    total += s.seconds;
    earlier += !s.how.empty();
  }
  steps.rows.push_back({"total", fmt::format("{:.1f}", total), ""});
  h.table(steps);
  if (earlier > 0)
    h.paragraph(fmt::format("Resumed (--resume): {} of the {} steps ran, in part or whole, before this run, which "
                            "wrote this report; the date and commit above are this run's.",
                            earlier, r.steps.size()));
  const std::vector<Claim> claims = all_claims(r);
  int holding = 0;
  for (const Claim& c : claims) holding += c.holds;
  h.paragraph(fmt::format("{} of the {} claims checked hold on this run.", holding, claims.size()));
}

void chapter4(HtmlReport& h, const ReproResults& r) {
  h.heading("Chapter 4: the real-time cleaner");
  add_table(h, "Table 4.1: comparison with exponential and Gaussian smoothing (MSE on the test split)",
            rows_of(r.cleaner, "4.1"));
  add_table(h, "Table 4.2: comparison with non-recurrent methods (MSE on the test split)", rows_of(r.cleaner, "4.2"));
  add_table(h, "Error per frame rate (one model, the same content at 30, 60 and 120 fps)", rows_of(r.cleaner, "fps"));
  const std::vector<JsonRow> ablations = rows_of(r.cleaner, "4.7");
  if (!ablations.empty()) add_table(h, "Fig. 4.7 / 4.8: ablations and drift", ablations);
  h.heading("Claims", 3);
  h.claims(claims_from_rows(r.cleaner));
  add_figures(h, r.figures_ch4);
}

void chapter5(HtmlReport& h, const ReproResults& r) {
  h.heading("Chapter 5: editing from control curves");
  add_table(h,
            "Table 5.1 leave-one-subject-out, the thesis's protocol and β = 1: MSE per face group, mean and standard "
            "deviation over the folds (both systems trained once per held-out subject)",
            rows_of(r.regressor_loso, "5.1-loso"));
  add_table(h, "Table 5.1 per leave-one-subject-out fold, β = 1", rows_of(r.regressor_loso, "5.1-fold"));
  add_table(h, "Table 5.1, the thesis's β = 1 (L2 penalty on the kernels): MSE per face group on the held-out subjects",
            rows_of(r.regressor_thesis_beta, "5.1"));
  add_table(h, "Table 5.1, mograd's β = 1e-5: MSE per face group on the held-out subjects, with the Holden baseline",
            rows_of(r.regressor, "5.1"));
  add_table(h,
            "Mouth closures kept by the closure's length (lips below 0.025 cm, mograd's β, Holden beside): whether a "
            "method loses the short closures, as over-smoothing would",
            rows_of(r.regressor, "5.10-length"));
  add_table(h, "Robustness (Fig. 5.12-5.13), mograd's β: share of implausible output frames per control edit",
            rows_of(r.regressor, "robustness"));
  h.heading("Claims", 3);
  h.claims(chapter5_claims(r));
  add_figures(h, r.figures_ch5);
}

void chapter6(HtmlReport& h, const ReproResults& r) {
  h.heading("Chapter 6: inpainting");
  add_table(h,
            "Gap filling (visemes guidance), the thesis's loss weights (§6.2.4: w_adv 1, α_gt on the kept frames, "
            "absolute errors, the critic on distances in cm; the thesis's whole fill): the GAN against linear and cubic "
            "interpolation in erased gaps (75 frames at --quick and --full)",
            rows_of(r.gan_visemes_thesis_weights, "gaps"));
  add_table(h,
            "Gap filling (visemes guidance), mograd's loss weights (w_adv 0.05, α_gt on the erased frames, squared "
            "errors, distances scaled to the weights' rms; the fill added to the straight line through the gap, which "
            "the generator reads): the same gaps; this GAN is the one of Table 6.3 and the drawn fill",
            rows_of(r.gan_visemes, "gaps"));
  add_table(h,
            "Noisy guidance as §6.3.3.2: whole performance test takes erased and regenerated from the noisy track, "
            "beside the chapter 4 cleaner on the same track (the GAN trained on the performance takes)",
            rows_of(r.gan_noisy, "whole_takes"));
  add_table(h, "Noisy guidance compared with the chapter 4 cleaner on the same gaps (performance takes)",
            rows_of(r.gan_noisy, "gaps"));
  add_table(h, "Gap filling without guidance (occlusion): the gaps filled from their context alone",
            rows_of(r.gan_none, "gaps"));
  add_table(h, "Table 6.3: editing effort (cubic Bezier control points within 0.01) and inference time, mean per gap (the thesis's edits were 19-116 frames long, ours are the evaluation's gaps)",
            table_6_3_means(r), {"table", "sequence"});
  add_table(h, "Table 6.4: the whole take rebuilt from the 8 control curves (GAN, controls guidance, beside chapter 5)",
            rows_of(r.gan_controls, "6.4"));
  h.heading("Claims", 3);
  h.claims(chapter6_claims(r));
  add_figures(h, r.figures_ch6);
}

void training_curves(HtmlReport& h, const ReproResults& r) {
  h.heading("Training curves");
  h.paragraph("Each training's per-epoch log (the *.log.csv beside its checkpoint), every metric against the epoch.");
  for (const Figure& log : r.training_logs) h.figure(log.caption, training_curve_svg(log.svg_path, log.caption));
}

}  // namespace

std::vector<Claim> all_claims(const ReproResults& r) {
  std::vector<Claim> claims = claims_from_rows(r.cleaner);
  for (const Claim& c : chapter5_claims(r)) claims.push_back(c);
  for (const Claim& c : chapter6_claims(r)) claims.push_back(c);
  return claims;
}

RenderedReport render_report(const ReproResults& r) {
  HtmlReport h("mograd repro: Berson 2021's tables, the thesis's figures beside ours");
  overview(h, r);
  chapter4(h, r);
  chapter5(h, r);
  chapter6(h, r);
  training_curves(h, r);
  return {h.html(), h.markdown()};
}

}  // namespace mograd::report
