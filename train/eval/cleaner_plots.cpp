#include "train/eval/cleaner_plots.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>

#include "train/data/windows.h"
#include "train/eval/smoothing.h"
#include "train/eval/svg_plot.h"

namespace mograd {
namespace {

constexpr double kSpanSeconds = 4.0;

// The channel named `preferred` when the data has it, else the first whose name starts
// with `prefix`, else channel 0.
std::int64_t pick_channel(const std::vector<std::string>& channels, const std::string& preferred,
                          const std::string& prefix) {
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (channels[c] == preferred) return static_cast<std::int64_t>(c);
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (channels[c].rfind(prefix, 0) == 0) return static_cast<std::int64_t>(c);
  return 0;
}

struct Curves {
  std::string name;
  Tensor track;  // [T, C]
  svg::LineStyle style;
};

svg::Panel panel(const std::string& channel_name, std::int64_t c, const Sequence& s, std::int64_t t0, std::int64_t t1,
                 const std::vector<Curves>& curves) {
  svg::Panel p;
  p.y_label = channel_name;
  p.x_label = "time (s)";
  const std::int64_t C = s.clean.shape()[1];
  const double* time = s.time.data<double>();
  for (const Curves& k : curves) {
    svg::Series series{k.name, {}, {}, k.style};
    const float* v = k.track.data<float>();
    for (std::int64_t t = t0; t < t1; ++t) {
      series.x.push_back(time[t]);
      series.y.push_back(v[t * C + c]);
    }
    p.series.push_back(std::move(series));
  }
  return p;
}

}  // namespace

std::vector<std::string> write_cleaner_plots(const std::string& dir, const std::vector<Sequence>& test, Cleaner& model,
                                             const std::vector<std::string>& channels) {
  std::filesystem::create_directories(dir);
  const std::int64_t blink = pick_channel(channels, "eyeBlinkLeft", "eye");
  const std::int64_t lip = pick_channel(channels, "mouthUpperUpRight", "mouth");
  const std::int64_t brow = pick_channel(channels, "browInnerUp", "brow");
  // The deepest blink of the test split, where the clean track and the noisy one differ most.
  const Sequence* best = &test.front();
  std::int64_t centre = 0;
  double depth = -1;
  const std::int64_t C = static_cast<std::int64_t>(channels.size());
  for (const Sequence& s : test) {
    const float* clean = s.clean.data<float>();
    const float* noisy = s.noisy.data<float>();
    for (std::int64_t t = 0; t < s.frames(); ++t) {
      const double lost = clean[t * C + blink] - noisy[t * C + blink];
      if (clean[t * C + blink] > 0.8 && lost > depth) {
        depth = lost;
        best = &s;
        centre = t;
      }
    }
  }
  const Sequence& s = *best;
  const std::int64_t half = std::llround(kSpanSeconds * s.fps / 2);
  const std::int64_t t0 = std::max<std::int64_t>(0, centre - half), t1 = std::min(s.frames(), centre + half);
  const Tensor ours = model.clean(s.noisy, frame_deltas(s));
  const std::vector<Curves> cleaned{{"noisy input", s.noisy, svg::LineStyle::dotted},
                                    {"ours", ours, svg::LineStyle::solid},
                                    {"ground truth", s.clean, svg::LineStyle::dashed}};
  const std::vector<Curves> smoothing{{"noisy input", s.noisy, svg::LineStyle::dotted},
                                      {"exponential γ 0.3", exponential_smoothing(s.noisy, 0.3), svg::LineStyle::solid},
                                      {"Gaussian σ 5", gaussian_smoothing(s.noisy, 5.0), svg::LineStyle::solid},
                                      {"ours", ours, svg::LineStyle::solid},
                                      {"ground truth", s.clean, svg::LineStyle::dashed}};
  const std::string where = fmt::format("{} ({} fps), {:.1f}–{:.1f} s", s.id, s.fps, s.time.data<double>()[t0],
                                        s.time.data<double>()[t1 - 1]);
  const std::vector<std::string> files = cleaner_plot_files(dir);
  auto write = [&](const std::string& file, const std::string& title, std::vector<svg::Panel> panels) {
    svg::Figure fig;
    fig.title = title + " — " + where;
    fig.panels = std::move(panels);
    svg::write_svg_file(file, svg::render_svg(fig));
  };
  write(files[0], "Fig. 4.3: a blink regains its full closure",
        {panel(channels[blink], blink, s, t0, t1, cleaned)});
  write(files[1], "Fig. 4.4: lips and brows corrected",
        {panel(channels[lip], lip, s, t0, t1, cleaned), panel(channels[brow], brow, s, t0, t1, cleaned)});
  write(files[2], "Fig. 4.5: smoothing against the cleaner",
        {panel(channels[blink], blink, s, t0, t1, smoothing), panel(channels[lip], lip, s, t0, t1, smoothing)});
  return files;
}

std::string write_window_plot(const std::string& dir, std::vector<WindowPoint> points) {
  std::vector<double> windows;
  for (const WindowPoint& p : points)
    if (std::isfinite(p.window_s) && std::find(windows.begin(), windows.end(), p.window_s) == windows.end())
      windows.push_back(p.window_s);
  if (windows.size() < 2) return "";
  std::sort(points.begin(), points.end(), [](const WindowPoint& a, const WindowPoint& b) {
    return a.variant != b.variant ? a.variant < b.variant : a.window_s < b.window_s;
  });
  svg::Figure fig;
  fig.title = "Fig. 4.7: error against the training window length, per variant (test split)";
  svg::Panel mse, mae;
  mse.y_label = "MSE";
  mae.y_label = "MAE";
  mae.x_label = "training window (s)";
  for (const WindowPoint& p : points) {
    if (!std::isfinite(p.window_s)) continue;
    if (mse.series.empty() || mse.series.back().name != p.variant) {
      mse.series.push_back({p.variant, {}, {}});
      mae.series.push_back({p.variant, {}, {}});
    }
    for (auto [panel, y] : {std::pair{&mse, p.mse}, std::pair{&mae, p.mae}}) {
      panel->series.back().x.push_back(p.window_s);
      panel->series.back().y.push_back(y);
    }
  }
  fig.panels = {std::move(mse), std::move(mae)};
  std::filesystem::create_directories(dir);
  const std::string file = (std::filesystem::path(dir) / "fig4_7_window.svg").string();
  svg::write_svg_file(file, svg::render_svg(fig));
  return file;
}

std::vector<std::string> cleaner_plot_files(const std::string& dir) {
  std::vector<std::string> files;
  for (const char* name : {"fig4_3_blink.svg", "fig4_4_face.svg", "fig4_5_smoothing.svg"})
    files.push_back((std::filesystem::path(dir) / name).string());
  return files;
}

}  // namespace mograd
