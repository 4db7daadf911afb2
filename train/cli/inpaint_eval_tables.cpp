#include "train/cli/inpaint_eval_tables.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tensor/error.h"
#include "train/cli/json.h"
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

JsonLine effort_json(const std::string& method, const std::string& sequence, const EditingEffort& fill,
                     const EditingEffort& truth) {
  JsonLine l;
  l.field("table", "6.3").field("method", method).field("sequence", sequence);
  l.field("frames", static_cast<long long>(fill.frames)).field("channels", static_cast<long long>(fill.channels));
  l.field("bezier_points", static_cast<long long>(fill.control_points))
      .field("points_per_channel", fill.points_per_channel());
  l.field("mean_error", fill.mean_error).field("max_error", fill.max_error).field("tolerance", kBezierTolerance);
  l.field("truth_bezier_points", static_cast<long long>(truth.control_points));
  return l;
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
  if (json) {
    for (const EffortRow& r : rows)
      fmt::print("{}\n", effort_json(method, r.sequence, r.fill, r.truth)
                             .field("start", static_cast<long long>(r.start))
                             .field("seconds", r.seconds)
                             .field("sequence_frames", static_cast<long long>(r.sequence_frames))
                             .field("thesis_seconds", 0.13)
                             .str());
    // The mean edit, beside the thesis's (null where it has no row for this guidance).
    const double per_edit = n ? 1.0 / static_cast<double>(n) : NAN;
    const ThesisEffort thesis = thesis_effort(method);
    fmt::print("{}\n", JsonLine()
                           .field("table", "6.3")
                           .field("method", method)
                           .field("sequence", "mean")
                           .field("edits", static_cast<long long>(n))
                           .field("frames", static_cast<double>(fill.frames) * per_edit)
                           .field("thesis_frames", thesis.frames)
                           .field("bezier_points", static_cast<double>(fill.control_points) * per_edit)
                           .field("thesis_bezier_points", thesis.points)
                           .field("points_per_channel", fill.points_per_channel())
                           .field("mean_error", fill.mean_error)
                           .field("thesis_mean_error", thesis.error)
                           .field("max_error", fill.max_error)
                           .field("truth_bezier_points", static_cast<double>(truth.control_points) * per_edit)
                           .field("seconds", seconds * per_edit)
                           .field("thesis_seconds", thesis.seconds)
                           .field("max_seconds", slowest)
                           .str());
    return;
  }
  const std::int64_t channels = rows.empty() ? 0 : rows.front().fill.channels;
  fmt::print(
      "\nTable 6.3  Editing effort: cubic Bezier control points fitting each of the {} channels of the fill\n"
      "  within {} (every frame), and the generator's CPU time on the whole sequence. Thesis: 19-116 frames,\n"
      "  15-93 points, average error 0.010-0.012, inference 0.12-0.14 s. 'Manual' is the thesis's 12-30 s\n"
      "  per keyframe (two animators timed) applied to our counts, not a measurement.\n",
      channels, kBezierTolerance);
  fmt::print("  {:<24} {:>6} {:>7} {:>8} {:>9} {:>11} {:>15} {:>9}\n", "edit (sequence@frame)", "frames", "points",
             "/channel", "avg error", "real motion", "manual", "inference");
  for (const EffortRow& r : rows)
    fmt::print("  {:<24} {:>6} {:>7} {:>8} {:>9} {:>11} {:>15} {:>8}s\n", fmt::format("{}@{}", r.sequence, r.start),
               r.fill.frames, r.fill.control_points, format_number(r.fill.points_per_channel(), 1),
               format_number(r.fill.mean_error, 4), r.truth.control_points, manual_minutes(r.fill.control_points),
               format_number(r.seconds, 4));
  if (n)
    fmt::print("  {:<24} {:>6} {:>7} {:>8} {:>9} {:>11} {:>15} {:>8}s\n", fmt::format("mean of {} edits", n),
               format_number(double(fill.frames) / n, 0), format_number(double(fill.control_points) / n, 0),
               format_number(fill.points_per_channel(), 1), format_number(fill.mean_error, 4),
               format_number(double(truth.control_points) / n, 0),
               manual_minutes(static_cast<std::int64_t>(std::lround(double(fill.control_points) / n))),
               format_number(seconds / n, 4));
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
  lines.push_back({"gan_controls", "GAN, controls guidance", 0.014, &c.gan});

  const EditingLayout& layout = c.editing.layout;
  auto group_mse = [&](const EditingScore& s, FaceGroup g) -> double {
    for (std::size_t i = 0; i < layout.groups.size(); ++i)
      if (layout.groups[i].group == g) return s.mse(i);
    return NAN;
  };
  if (json) {
    for (const Line& l : lines)
      fmt::print("{}\n", JsonLine()
                             .field("table", "6.4")
                             .field("method", l.method)
                             .field("mse", c.mse(*l.score))
                             .field("thesis_mse", l.thesis)
                             .field("lower_face", group_mse(*l.score, FaceGroup::lower_face))
                             .field("eyelids", group_mse(*l.score, FaceGroup::eyelids))
                             .field("upper_face", group_mse(*l.score, FaceGroup::upper_face))
                             .field("channels", static_cast<long long>(c.compared_channels))
                             .field("takes", static_cast<long long>(c.editing.takes))
                             .field("frames", static_cast<long long>(c.editing.frames))
                             .str());
    fmt::print("{}\n", JsonLine()
                           .field("table", "6.4")
                           .field("method", "gan_controls_all_channels")
                           .field("mse", c.gan_all_channels_mse)
                           .field("channels", static_cast<long long>(layout.channels.size()))
                           .str());
  } else {
    fmt::print(
        "\nTable 6.4  The whole take erased, rebuilt from the 8 control curves: MSE over the {} channels of\n"
        "  ch. 5's lower-face and eyelid groups, every frame of {} takes ({} frames). The upper face's\n"
        "  network reads brow distances the GAN does not get: apart, not in the MSE.\n",
        c.compared_channels, c.editing.takes, c.editing.frames);
    fmt::print("  {:<28} {:>7} {:>9} {:>11} {:>9} {:>11}\n", "method", "thesis", "MSE", "lower face", "eyelids",
               "upper face");
    for (const Line& l : lines)
      fmt::print("  {:<28} {:>7} {:>9} {:>11} {:>9} {:>11}\n", l.label, format_number(l.thesis, 3),
                 format_number(c.mse(*l.score)), format_number(group_mse(*l.score, FaceGroup::lower_face)),
                 format_number(group_mse(*l.score, FaceGroup::eyelids)),
                 format_number(group_mse(*l.score, FaceGroup::upper_face)));
    fmt::print("  (the GAN over all {} channels: {})\n", layout.channels.size(), format_number(c.gan_all_channels_mse));
  }

  // The thesis's ordering: the GAN below both regression systems it was compared with.
  const double gan = c.mse(c.gan);
  double best_other = std::numeric_limits<double>::infinity();
  std::string others;
  for (const Line& l : lines) {
    if (l.score == &c.gan || l.method == editing_method_name(EditingMethod::regressor)) continue;
    best_other = std::min(best_other, c.mse(*l.score));
    others += fmt::format("{}{} {}", others.empty() ? "" : ", ", l.method, format_number(c.mse(*l.score)));
  }
  return {
      "Table 6.4: the controls-guided GAN rebuilds the animation from the 8 controls with a lower MSE than "
      "ch. 5 and Holden",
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
