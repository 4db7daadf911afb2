#include "train/cli/inpaint_command.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <fmt/format.h>

#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "tensor/random.h"
#include "train/cli/inpaint_guidance.h"
#include "train/cli/output_path.h"
#include "train/cli/take_io.h"
#include "train/data/csv.h"
#include "train/data/csv_rows.h"
#include "train/data/dataset_io.h"
#include "train/eval/channel_series.h"
#include "train/eval/gap_interpolation.h"
#include "train/eval/svg_plot.h"
#include "train/models/inpaint_apply.h"
#include "train/models/inpaint_training.h"
#include "train/cli/number_checks.h"

namespace mograd {
namespace {

// The plotted channels, where the model animates them: the jaw, the lips, an eyelid.
constexpr const char* kPlotChannels[] = {"jawOpen", "mouthClose", "eyeBlinkLeft"};

// The take with the model's channels replaced by `filled` [T, N] inside the gaps, clipped
// to the weights' range [0, 1] unless `raw` (what an animation tool takes, as mograd clean).
Sequence filled_take(const Take& take, const Tensor& filled, const std::vector<FrameGap>& gaps, bool raw) {
  Tensor values = take.model_view.clean.clone();
  const std::int64_t N = values.shape()[1];
  float* out = values.data<float>();
  const float* f = filled.data<float>();
  for (const FrameGap& g : gaps)
    for (std::int64_t i = g.begin * N; i < g.end * N; ++i) out[i] = raw ? f[i] : std::clamp(f[i], 0.0f, 1.0f);
  return with_model_channels(take, values);
}


// The interpolation baseline: each gap a straight line between its kept neighbours; a gap at
// an end of the take has only one, so it gets no line there (NaN: the plot leaves it out).
Tensor linear_fill(const Tensor& input, const std::vector<FrameGap>& gaps) {
  Tensor out = input;
  const std::int64_t T = input.shape()[0], N = input.shape()[1];
  for (const FrameGap& g : gaps) {
    if (g.begin >= 1 && g.end < T) {
      out = linear_gap_fill(out, g);
      continue;
    }
    out = out.clone();
    std::fill(out.data<float>() + g.begin * N, out.data<float>() + g.end * N, std::numeric_limits<float>::quiet_NaN());
  }
  return out;
}

void plot_fillings(const std::string& path, const InpaintArgs& a, const Take& take, const std::vector<FrameGap>& gaps,
                   const std::vector<Tensor>& samples, const std::vector<std::string>& channels) {
  const Tensor& input = take.model_view.clean;
  const Tensor linear = linear_fill(input, gaps);
  std::int64_t longest = 0;
  for (const FrameGap& g : gaps) longest = std::max(longest, g.end - g.begin);
  // The gaps with context either side, to see how the fill meets the kept frames.
  const std::int64_t margin = std::max<std::int64_t>(25, longest / 2);
  const std::int64_t lo = std::max<std::int64_t>(0, gaps.front().begin - margin);
  const std::int64_t hi = std::min<std::int64_t>(input.shape()[0] - 1, gaps.back().end + margin);
  const std::vector<double> frames = frame_axis(lo, hi);
  svg::Figure fig;
  fig.title = fmt::format("{}: mask {} filled by {}", a.in, a.mask, a.model);
  std::vector<std::int64_t> shown;
  for (const char* name : kPlotChannels)
    if (const std::int64_t n = channel_column(channels, name); n >= 0) shown.push_back(n);
  for (std::int64_t n = 0; shown.empty() && n < std::min<std::int64_t>(3, static_cast<std::int64_t>(channels.size())); ++n)
    shown.push_back(n);
  for (const std::int64_t n : shown) {
    svg::Panel& p = fig.panels.emplace_back();
    p.y_label = channels[n];
    p.x_label = "frame";
    for (const FrameGap& g : gaps)
      p.bands.push_back({static_cast<double>(g.begin), static_cast<double>(g.end - 1), fmt::format("{}:{}", g.begin, g.end)});
    p.series.push_back({"input", frames, channel_series(input, n, lo, hi), svg::LineStyle::dotted});
    p.series.push_back({"linear", frames, channel_series(linear, n, lo, hi), svg::LineStyle::dashed});
    for (std::size_t k = 0; k < samples.size(); ++k)
      p.series.push_back({fmt::format("sample {} (seed {})", k + 1, a.seed + k), frames, channel_series(samples[k], n, lo, hi)});
  }
  svg::write_svg_file(path, svg::render_svg(fig));
}

}  // namespace

std::string inpaint_sample_path(const std::string& out, std::int64_t k, std::int64_t samples) {
  if (samples == 1) return out;
  std::filesystem::path p(out);
  p.replace_filename(fmt::format("{}_{}{}", p.stem().string(), k, p.extension().string()));
  return p.string();
}

void add_inpaint_command(CLI::App& app, InpaintArgs& a) {
  CLI::App* cmd = app.add_subcommand("inpaint", "Fill erased frames of a take with a chapter 6 inpainting GAN");
  cmd->add_option("--model", a.model, "A model of `mograd train inpaint`")->required()->check(CLI::ExistingFile);
  cmd->add_option("--in", a.in, "The take: a dataset (.h5) or a CSV (Live Link Face or plain, as mograd import reads)")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--seq", a.seq, "Sequence id of a dataset (default: its first)");
  cmd->add_option("--mask", a.mask, "Frames to fill, a:b[,c:d...]: half-open ranges [a, b) of 0-based frames")->required();
  cmd->add_option("--keyframes", a.keyframes, "Keyframes CSV (keyframes models): the take's columns and a frame (or time) column")
      ->check(CLI::ExistingFile);
  cmd->add_option("--noisy", a.noisy, "Noisy track CSV in the take's layout (noisy models; default: a dataset's own)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--visemes", a.visemes, "frame,viseme CSV, class 0..17 or name (viseme models; default: a dataset's own)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a.out, "The filled take: .csv (the input's layout) or .h5")->check(in_existing_directory())->required();
  cmd->add_option("--samples", a.samples, "Fillings to draw, each from its own noise; N > 1 writes OUT_1 ... OUT_N")
      ->check(integer_in(1, 1000));
  cmd->add_option("--seed", a.seed, "Noise seed of the first sample (sample k uses seed + k - 1)")->check(non_negative_integer());
  cmd->add_flag("--raw", a.raw, "Write the generator's output as it is (by default the filled frames are clipped to [0, 1])");
  cmd->add_option("--plot", a.plot, "An SVG of the filled jaw, lip and eyelid channels against linear interpolation")->check(in_existing_directory());
  refuse_outputs_over_inputs(cmd,
                             {{"--out",
                               [&a](const std::string& out) {
                                 std::vector<std::string> paths;
                                 for (std::int64_t k = 1; k <= a.samples; ++k) paths.push_back(inpaint_sample_path(out, k, a.samples));
                                 return paths;
                               }},
                              {"--plot"}},
                             {"--model", "--in", "--keyframes", "--noisy", "--visemes"});
}

int run_inpaint(const InpaintArgs& a) {
  Generator gen;
  const InpaintNetworks nets = load_inpaint_networks(a.model, gen);
  const std::vector<std::string>& channels = nets.config.channels;
  const Take take = read_take(a.in, a.seq, channels, "inpaint");
  const std::int64_t T = take.model_view.frames();
  const std::vector<FrameGap> gaps = parse_frame_ranges(a.mask, T);
  const Tensor guidance = read_inpaint_guidance(nets.config.guide, {a.keyframes, a.noisy, a.visemes}, take.model_view,
                                                channels, a.model);
  // The generator learned motion at 25 fps; it runs at any rate, but fills slower or faster motion then.
  if (std::abs(take.sequence.fps - kInpaintFps) > 0.5)
    fmt::print(stderr, "mograd: note: {} is at {:g} fps, the model was trained at {:g} fps\n", a.in, take.sequence.fps,
               kInpaintFps);
  std::int64_t erased = 0;
  for (const FrameGap& g : gaps) erased += g.end - g.begin;
  std::vector<Tensor> samples;
  for (std::int64_t k = 1; k <= a.samples; ++k) {
    samples.push_back(inpaint_take(*nets.gen, take.model_view.clean, gaps, guidance, a.seed + k - 1));
    const std::string path = inpaint_sample_path(a.out, k, a.samples);
    write_take(path, take, filled_take(take, samples.back(), gaps, a.raw));
    fmt::print("{}: {} of {} frames filled ({} guidance, seed {})\n", path, erased, T,
               inpaint_guide_name(nets.config.guide), a.seed + k - 1);
  }
  if (!a.plot.empty()) {
    plot_fillings(a.plot, a, take, gaps, samples, channels);
    fmt::print("{}: plot of {} sample(s) against linear interpolation\n", a.plot, samples.size());
  }
  return 0;
}

}  // namespace mograd
