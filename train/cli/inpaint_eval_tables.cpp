#include "train/cli/inpaint_eval_tables.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tensor/error.h"
#include "train/cli/result_table.h"
#include "train/data/channel_match.h"
#include "train/eval/controls_comparison.h"
#include "train/cli/unseen_model.h"
#include "train/io/checkpoint_config.h"

namespace mograd {
namespace {

// The thesis's time to set one keyframe by hand (ch. 6.4.1: 20–50 minutes per 100 frames,
// from timing two animators): what it multiplies its Bézier counts by.
constexpr double kThesisKeySecondsLow = 12, kThesisKeySecondsHigh = 30;

// Table 6.3 of the thesis, its mean edit per guidance: frames, Bézier points, average error
// and inference seconds. It has rows for occlusion (no guidance), visemes and noisy; other
// guidance gets no thesis figures.
struct ThesisEffort {
  const char* method;
  double frames, points, error, seconds;
};
constexpr ThesisEffort kThesisEffort[] = {
    {"gan_none", 62, 36, 0.010, 0.14}, {"gan_visemes", 19, 15, 0.012, 0.12}, {"gan_noisy", 116, 93, 0.010, 0.12}};

ThesisEffort thesis_effort(const std::string& method) {
  for (const ThesisEffort& t : kThesisEffort)
    if (method == t.method) return t;
  return {"", NAN, NAN, NAN, NAN};
}

std::string manual_minutes(std::int64_t points) {
  return fmt::format("{:.0f}-{:.0f} min", points * kThesisKeySecondsLow / 60, points * kThesisKeySecondsHigh / 60);
}

// A ch. 5 model for Table 6.4, refused unless it held out every subject of `takes` (else it
// would be scored on takes it was trained on).
std::unique_ptr<EditingSystem> load_unseen_editing_system(const std::string& path, const std::vector<Sequence>& takes,
                                                          const Dataset& ds, const std::string& data_path) {
  const Checkpoint file = load_checkpoint(path, kRegressorModel);
  require_held_out(file, path, takes, data_path,
                   "Table 6.4 needs a model that held out the test subjects (mograd train regressor --holdout)");
  std::unique_ptr<EditingSystem> system = EditingSystem::from_checkpoint(file, path);
  require_same_channels(system->layout().channels, path, ds.channels, data_path);
  return system;
}

}  // namespace

void print_effort_table(const std::string& method, const std::vector<EffortRow>& rows, bool json) {
  EditingEffort fill, truth;
  double seconds = 0, slowest = 0;
  for (const EffortRow& r : rows) {
    fill.add(r.fill);
    truth.add(r.truth);
    seconds += r.seconds;
    slowest = std::max(slowest, r.seconds);
  }
  const auto n = static_cast<std::int64_t>(rows.size());
  const std::int64_t channels = rows.empty() ? 0 : rows.front().fill.channels;
  // An edit's row and the mean's share one column order; each leaves out what it does not have
  // (an edit no thesis figures, the mean no start), so their JSON lines keep their own fields.
  ResultTable t(
      "6.3",
      fmt::format(
          "Table 6.3  Editing effort: cubic Bezier control points fitting each of the {} channels of the fill\n"
          "  within {} (every frame), and the generator's CPU time on the whole sequence. Thesis: 19-116 frames,\n"
          "  15-93 points, average error 0.010-0.012, inference 0.12-0.14 s. 'Manual' is the thesis's 12-30 s\n"
          "  per keyframe (two animators timed) applied to our counts, not a measurement.",
          channels, kBezierTolerance),
      {{"method", ""},
       {"sequence", ""},
       {"", "edit (sequence@frame)", -24},
       {"edits", ""},
       {"frames", "frames", 6, 0},
       {"thesis_frames", ""},
       {"channels", ""},
       {"bezier_points", "points", 7, 0},
       {"thesis_bezier_points", ""},
       {"points_per_channel", "/channel", 8, 1},
       {"mean_error", "avg error", 9, 4},
       {"thesis_mean_error", ""},
       {"max_error", ""},
       {"tolerance", ""},
       {"truth_bezier_points", "real motion", 11, 0},
       {"", "manual", 15},
       {"start", ""},
       {"seconds", ""},
       {"", "inference", 9},
       {"sequence_frames", ""},
       {"thesis_seconds", ""},
       {"max_seconds", ""}});
  const ResultTable::Cell absent = ResultTable::Absent{};
  auto integer = [](std::int64_t v) { return static_cast<long long>(v); };
  for (const EffortRow& r : rows)
    t.add({method, r.sequence, fmt::format("{}@{}", r.sequence, r.start), absent, integer(r.fill.frames), absent,
           integer(r.fill.channels), integer(r.fill.control_points), absent, r.fill.points_per_channel(),
           r.fill.mean_error, absent, r.fill.max_error, kBezierTolerance, integer(r.truth.control_points),
           manual_minutes(r.fill.control_points), integer(r.start), r.seconds, format_number(r.seconds, 4) + "s",
           integer(r.sequence_frames), 0.13, absent});
  // The mean edit, beside the thesis's (null where it has no row for this guidance); in JSON
  // even without edits, in text only with some.
  if (n || json) {
    const double per_edit = n ? 1.0 / static_cast<double>(n) : NAN;
    const ThesisEffort thesis = thesis_effort(method);
    const double points = static_cast<double>(fill.control_points) * per_edit;
    t.add({method, "mean", fmt::format("mean of {} edits", n), integer(n), static_cast<double>(fill.frames) * per_edit,
           thesis.frames, absent, points, thesis.points, fill.points_per_channel(), fill.mean_error, thesis.error,
           fill.max_error, absent, static_cast<double>(truth.control_points) * per_edit,
           n ? manual_minutes(static_cast<std::int64_t>(std::lround(points))) : std::string("-"), absent,
           seconds * per_edit, format_number(seconds * per_edit, 4) + "s", absent, thesis.seconds, slowest});
  }
  t.print(json);
}

namespace {

// Table 6.4 beside the thesis's figures, and whether the GAN is best.
ThesisClaim print_controls_table(const ControlsComparison& c, bool json) {
  struct Line {
    std::string method, label;
    double thesis;
    const EditingScore* score;
  };
  std::vector<Line> lines;
  const auto& methods = c.editing.methods;
  auto add = [&](EditingMethod m, const char* label, double thesis) {
    if (const auto it = methods.find(m); it != methods.end())
      lines.push_back({editing_method_name(m), label, thesis, &it->second});
  };
  add(EditingMethod::holden, "Holden et al. 2016 [HSK16]", 0.016);
  add(EditingMethod::ours, "Chapter 5 (regressor + AE)", 0.018);
  add(EditingMethod::regressor, "Chapter 5 regressor only", NAN);
  lines.push_back({"mean_pose", "Mean pose (mograd's)", NAN, &c.editing.mean_pose});
  lines.push_back({"gan_controls", "GAN, controls guidance", 0.014, &c.gan});

  const EditingLayout& layout = c.editing.layout;
  auto group_mse = [&](const EditingScore& s, FaceGroup g) -> double {
    for (std::size_t i = 0; i < layout.groups.size(); ++i)
      if (layout.groups[i].group == g) return s.mse(i);
    return NAN;
  };
  // The GAN over all channels is a row of its own: the MSE and the channel count, no more.
  ResultTable t("6.4",
                fmt::format("Table 6.4  The whole take erased, rebuilt from the 8 control curves: MSE over the {} channels of\n"
                            "  ch. 5's lower-face and eyelid groups, every frame of {} takes ({} frames). The upper face's\n"
                            "  network reads brow distances the GAN does not get: apart, not in the MSE.",
                            c.compared_channels, c.editing.takes, c.editing.frames),
                {{"method", ""},
                 {"", "method", -28},
                 {"mse", "MSE"},
                 {"thesis_mse", "thesis", 7, 3},
                 {"lower_face", "lower face", 11},
                 {"eyelids", "eyelids", 9},
                 {"upper_face", "upper face", 11},
                 {"channels", ""},
                 {"takes", ""},
                 {"frames", ""}});
  const ResultTable::Cell absent = ResultTable::Absent{};
  for (const Line& l : lines)
    t.add({l.method, l.label, c.mse(*l.score), l.thesis, group_mse(*l.score, FaceGroup::lower_face),
           group_mse(*l.score, FaceGroup::eyelids), group_mse(*l.score, FaceGroup::upper_face),
           static_cast<long long>(c.compared_channels), static_cast<long long>(c.editing.takes),
           static_cast<long long>(c.editing.frames)});
  t.add({"gan_controls_all_channels", fmt::format("GAN over all {} channels", layout.channels.size()), c.gan_all_channels_mse,
         absent, absent, absent, absent, static_cast<long long>(layout.channels.size()), absent, absent});
  t.print(json);

  // The thesis's ordering, against the strongest other row: the GAN below both regression
  // systems it was compared with, chapter 5's regressor alone and the mean pose too.
  const double gan = c.mse(c.gan);
  double best_other = std::numeric_limits<double>::infinity();
  std::string others;
  for (const Line& l : lines) {
    if (l.score == &c.gan) continue;
    best_other = std::min(best_other, c.mse(*l.score));
    others += fmt::format("{}{} {}", others.empty() ? "" : ", ", l.method, format_number(c.mse(*l.score)));
  }
  return {
      "Table 6.4: the controls-guided GAN rebuilds the animation from the 8 controls with a lower MSE than "
      "ch. 5 (with and without its autoencoder), Holden and the mean pose",
      gan < best_other,
      fmt::format("GAN {} vs {} (thesis 0.014 vs holden 0.016, ours 0.018)", format_number(gan), others)};
}

}  // namespace

ThesisClaim controls_table(InpaintGenerator& generator, const DistanceMap& controls,
                            const std::vector<std::string>& editing_paths, const std::vector<Sequence>& test,
                            const Dataset& ds, const std::string& data_path, std::uint64_t seed, bool json) {
  std::vector<std::unique_ptr<EditingSystem>> loaded;
  std::vector<EditingSystem*> systems;
  for (const std::string& path : editing_paths) {
    loaded.push_back(load_unseen_editing_system(path, test, ds, data_path));
    systems.push_back(loaded.back().get());
  }
  return print_controls_table(compare_from_controls(generator, controls, systems, test, seed), json);
}

}  // namespace mograd
