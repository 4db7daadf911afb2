#include "train/eval/editing_eval.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <set>

#include "tensor/error.h"
#include "train/eval/mean_pose.h"
#include "train/eval/svg_plot.h"

namespace mograd {
namespace {

// One distance column of [T, D] distances, in double for the figure.
std::vector<double> distance_column(const Tensor& distances, std::int64_t d) {
  const std::int64_t T = distances.size(0), D = distances.size(1);
  const float* p = distances.data<float>();
  std::vector<double> column(static_cast<std::size_t>(T));
  for (std::int64_t t = 0; t < T; ++t) column[static_cast<std::size_t>(t)] = p[t * D + d];
  return column;
}

void add_counts(std::vector<ClosureCounts>& into, const std::vector<ClosureCounts>& from) {
  if (into.empty()) into.resize(from.size());
  for (std::size_t i = 0; i < from.size(); ++i) into[i].add(from[i]);
}

}  // namespace

void add_method_score(EditingScore& into, const EditingScore& from) {
  if (into.sse.empty()) into.sse.assign(from.sse.size(), 0.0), into.values.assign(from.values.size(), 0);
  for (std::size_t g = 0; g < from.sse.size(); ++g) into.sse[g] += from.sse[g], into.values[g] += from.values[g];
  add_counts(into.mouth, from.mouth);
  add_counts(into.eyelid, from.eyelid);
  add_counts(into.mouth_by_length, from.mouth_by_length);
  for (const auto& [name, p] : from.robustness) into.robustness[name].add(p);
}

EditingScore score_editing_take(const EditingLayout& layout, const Tensor& truth, const Tensor& predicted,
                               const std::vector<double>& thresholds) {
  EditingScore s;
  const std::int64_t T = truth.size(0), C = truth.size(1);
  const float* x = truth.data<float>();
  const float* y = predicted.data<float>();
  for (const GroupLayout& g : layout.groups) {
    double sse = 0.0;
    for (std::int64_t t = 0; t < T; ++t)
      for (std::int64_t c : g.channels) sse += std::pow(double(y[t * C + c]) - double(x[t * C + c]), 2);
    s.sse.push_back(sse);
    s.values.push_back(T * static_cast<std::int64_t>(g.channels.size()));
  }
  const Tensor dt = layout.measure(truth), dp = layout.measure(predicted);
  s.mouth = closure_curve(dt, dp, layout.distance_index(kMouthClosureDistance), thresholds);
  s.eyelid = closure_curve(dt, dp, layout.distance_index(kEyelidClosureDistance), thresholds);
  s.mouth_by_length = closures_by_length(dt, dp, layout.distance_index(kMouthClosureDistance), kClosureLengthThresholdCm);
  return s;
}

std::vector<double> closure_thresholds() {
  std::vector<double> t;
  for (int i = 1; i <= 24; ++i) t.push_back(0.025 * i);
  return t;
}

std::size_t nearest_threshold(const std::vector<double>& thresholds, double cm) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < thresholds.size(); ++i)
    if (std::abs(thresholds[i] - cm) < std::abs(thresholds[best] - cm)) best = i;
  return best;
}

double EditingScore::mse(std::size_t group) const {
  return values.at(group) ? sse.at(group) / static_cast<double>(values.at(group)) : NAN;
}

void EditingReport::add(const EditingReport& o) {
  if (o.thresholds != thresholds) fail("[editing] cannot pool reports over different thresholds");
  subjects.insert(subjects.end(), o.subjects.begin(), o.subjects.end());
  takes += o.takes;
  frames += o.frames;
  for (const auto& [m, s] : o.methods) add_method_score(methods[m], s);
  add_method_score(mean_pose, o.mean_pose);
  for (const LipCurve& c : o.lip_curves)
    if (lip_curves.size() < kLipCurveTakes) lip_curves.push_back(c);
}

EditingReport evaluate_editing(const std::vector<EditingSystem*>& systems, const std::vector<Sequence>& takes, std::uint64_t seed) {
  if (systems.empty()) fail("[editing] nothing to evaluate");
  EditingReport r;
  r.layout = systems.front()->layout();
  r.thresholds = closure_thresholds();
  for (const EditingSystem* s : systems)
    if (s->layout().channels != r.layout.channels) fail("[editing] the models to compare have different channels");
  const Tensor mean = mean_pose(takes);
  std::set<std::string> subjects;
  for (const Sequence& take : takes) {
    subjects.insert(take.subject);
    add_method_score(r.mean_pose, score_editing_take(r.layout, take.clean, held_pose(mean, take.frames()), r.thresholds));
    ++r.takes;
    r.frames += take.frames();
    const std::int64_t lips = r.layout.distance_index(kMouthClosureDistance);
    LipCurve* curve = nullptr;
    if (r.lip_curves.size() < kLipCurveTakes) {
      curve = &r.lip_curves.emplace_back();
      curve->take = take.id;
      curve->truth = distance_column(r.layout.measure(take.clean), lips);
    }
    for (EditingSystem* system : systems) {
      const EditingLayout& layout = system->layout();
      const Tensor controls = layout.measure(take.clean);
      for (EditingMethod m : system->methods()) {
        const Tensor animation = system->animate(controls, m);
        EditingScore score = score_editing_take(r.layout, take.clean, animation, r.thresholds);
        if (curve) curve->methods[m] = distance_column(r.layout.measure(animation), lips);
        // Every method sees the same edited controls: one generator per take and scenario.
        Generator gen(seed + static_cast<std::uint64_t>(r.takes));
        for (const Scenario& sc : robustness_scenarios()) {
          Tensor edited = controls.clone();
          sc.apply(edited, layout, gen);
          score.robustness[sc.name] = check_plausibility(layout, system->animate(edited, m));
        }
        add_method_score(r.methods[m], score);
      }
    }
  }
  r.subjects.assign(subjects.begin(), subjects.end());
  return r;
}

std::string closure_figure_svg(const EditingReport& report) {
  svg::Figure fig;
  fig.title = fmt::format("Closures kept (TPR) and invented (FPR) against the detection threshold — held out: {}",
                          fmt::join(report.subjects, ", "));
  struct PanelSpec {
    const char* title;
    bool mouth, tpr;
  };
  for (const PanelSpec& p : {PanelSpec{"mouth closures: TPR", true, true}, PanelSpec{"mouth closures: FPR", true, false},
                             PanelSpec{"right eyelid closures: TPR", false, true}, PanelSpec{"right eyelid closures: FPR", false, false}}) {
    svg::Panel& panel = fig.panels.emplace_back();
    panel.title = p.title;
    panel.x_label = fmt::format("threshold on {} (cm)", p.mouth ? kMouthClosureDistance : kEyelidClosureDistance);
    panel.y_label = p.tpr ? "TPR" : "FPR";
    panel.y_min = 0.0;
    if (p.tpr) panel.y_max = 1.0;
    for (const auto& [method, score] : report.methods) {
      const std::vector<ClosureCounts>& counts = p.mouth ? score.mouth : score.eyelid;
      svg::Series s{editing_method_name(method), report.thresholds, {}};
      for (const ClosureCounts& c : counts) s.y.push_back(p.tpr ? c.tpr() : c.fpr());
      panel.series.push_back(std::move(s));
    }
  }
  return svg::render_svg(fig);
}

std::string lip_curves_figure_svg(const EditingReport& report) {
  svg::Figure fig;
  fig.title = fmt::format("Inner-lip distance ({}) from each take's own controls — held out: {}",
                          kMouthClosureDistance, fmt::join(report.subjects, ", "));
  for (const LipCurve& c : report.lip_curves) {
    svg::Panel& panel = fig.panels.emplace_back();
    panel.title = c.take;
    panel.y_label = "cm";
    std::vector<double> frames(c.truth.size());
    for (std::size_t t = 0; t < frames.size(); ++t) frames[t] = static_cast<double>(t);
    panel.series.push_back({"ground truth", frames, c.truth, svg::LineStyle::solid, 0, 2.0});
    int colour = 1;
    for (const auto& [method, curve] : c.methods)
      panel.series.push_back({editing_method_name(method), frames, curve, svg::LineStyle::solid, colour++, 1.3});
  }
  if (!fig.panels.empty()) fig.panels.back().x_label = "frame";
  return svg::render_svg(fig);
}

}  // namespace mograd
