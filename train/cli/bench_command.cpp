#include "train/cli/bench_command.h"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <functional>
#include <vector>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/conv.h"
#include "layers/losses.h"
#include "layers/lstm.h"
#include "layers/unet.h"
#include "optim/adam.h"
#include "optim/regularization.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "train/cli/json.h"
#include "train/loop/progress.h"
#include "train/face/rig.h"
#include "train/models/cleaner_loss.h"
#include "train/models/cleaner_stream.h"

namespace mograd {
namespace {

// Uniform values in [0, 1): blendshape-like inputs (timing does not depend on them).
Tensor uniform(const Shape& shape, Generator& gen) {
  Tensor t = Tensor::empty(shape);
  float* v = t.data<float>();
  for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform());
  return t;
}

// What one repeat runs, and how many frames it processes.
struct Workload {
  std::function<void()> step;
  double frames_per_step;
};

Workload cleaner_step(std::int64_t B, std::int64_t T, Generator& gen) {
  const Rig rig = standard_rig();
  auto model = std::make_shared<Cleaner>(CleanerConfig{.channels = rig.channel_names()}, gen);
  auto opt = std::make_shared<Adam>(model->named_parameters());
  const std::int64_t M = rig.num_channels();
  const Tensor clean = uniform({T, B, M}, gen), noisy = uniform({T, B, M}, gen);
  const Tensor dt = Tensor::full({T, B, 1}, 1.0 / 60.0);
  const Tensor a = index_select(rig.distance_coefficients().a, 1, rig.distance_indices(kRoleLoss));
  model->train();
  return {[=] {
            const CleanerLoss loss = cleaner_loss(model->forward(noisy, dt), clean, noisy, dt, a, 1, {});
            opt->zero_grad();
            backward(loss.total);
            clip_grad_norm(opt->parameters(), 1.0);
            opt->step();
          },
          static_cast<double>(B * T)};
}

// The lower face's sizes: its control distances in, its blendshapes out.
std::pair<std::int64_t, std::int64_t> lower_face_sizes() {
  const Rig rig = standard_rig();
  return {static_cast<std::int64_t>(rig.control_indices(FaceGroup::lower_face).size()),
          static_cast<std::int64_t>(rig.channels_in(FaceGroup::lower_face).size())};
}

Workload unet_step(std::int64_t B, std::int64_t T, bool autoencoder, Generator& gen) {
  const auto [controls, outputs] = lower_face_sizes();
  const UNetOptions options{.widths = {32, 64, 128}};
  auto regressor = std::make_shared<UNet1D>(controls, outputs, gen, options);
  auto ae = std::make_shared<UNet1D>(outputs, outputs, gen, options);
  UNet1D& trained = autoencoder ? *ae : *regressor;
  if (autoencoder) regressor->requires_grad(false);
  auto opt = std::make_shared<Adam>(trained.named_parameters());
  const Tensor x = uniform({B, T, controls}, gen), y = uniform({B, T, outputs}, gen);
  regressor->train();
  ae->train();
  return {[=] {
            Var out = regressor->forward(Var(x));
            if (autoencoder) out = ae->forward(out);
            opt->zero_grad();
            backward(mse_loss(out, Var(y)));
            opt->step();
          },
          static_cast<double>(B * T)};
}

Workload layer_step(std::int64_t B, std::int64_t T, bool lstm, Generator& gen) {
  std::shared_ptr<UnaryModule> layer;
  if (lstm) layer = std::make_shared<LSTM>(128, 128, gen);
  else layer = std::make_shared<Conv1D>(128, 128, 3, gen, Conv1DOptions{.padding = 1});
  Var x(uniform({B, T, 128}, gen), true);
  return {[=]() mutable {
            x.zero_grad();
            for (Var& p : layer->parameters()) p.zero_grad();
            backward(sum(layer->forward(x)));
          },
          static_cast<double>(B * T)};
}

Workload stream_step(Generator& gen) {
  const Rig rig = standard_rig();
  auto model = std::make_shared<Cleaner>(CleanerConfig{.channels = rig.channel_names()}, gen);
  for (auto& [name, p] : model->named_parameters()) {  // trained-like weights (the output starts at 0)
    Tensor t = p.value();
    float* v = t.data<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform(-0.05, 0.05));
  }
  auto stream = std::make_shared<CleanerStream>(*model);
  auto frame = std::make_shared<std::vector<float>>(rig.num_channels(), 0.3f);
  constexpr int kFrames = 1000;
  return {[model, stream, frame] {  // the stream refers to the model: keep both alive
            for (int n = 0; n < kFrames; ++n) {
              (*frame)[n % frame->size()] = 0.3f + 0.01f * static_cast<float>(n % 5);
              stream->step(*frame, 1.0 / 60.0);
            }
          },
          static_cast<double>(kFrames)};
}

}  // namespace

void add_bench_command(CLI::App& app, BenchArgs& a) {
  CLI::App* cmd = app.add_subcommand("bench", "Time one training step of a model (or a layer, or a streamed frame)");
  cmd->add_option("what", a.what, "cleaner, regressor, autoencoder, lstm, conv1d or stream")
      ->required()
      ->check(CLI::IsMember({"cleaner", "regressor", "autoencoder", "lstm", "conv1d", "stream"}));
  cmd->add_option("--batch", a.batch, "Batch size (default 32; regressor and autoencoder 128)")->check(CLI::PositiveNumber);
  cmd->add_option("--frames", a.frames, "Frames per window (default 64)")->check(CLI::Range(2, 100000));
  cmd->add_option("--repeats", a.repeats, "Timed repeats (default 20); the median is reported")->check(CLI::Range(1, 100000));
  cmd->add_option("--warmup", a.warmup, "Untimed repeats first (default 3)")->check(CLI::Range(0, 100000));
  cmd->add_flag("--json", a.json, "One JSON object: name, threads, batch, frames, median_s, frames_per_s");
}

int run_bench(const BenchArgs& a) {
  Generator gen(1);
  const bool stream = a.what == "stream";
  const std::int64_t B = stream ? 1 : a.batch > 0 ? a.batch : (a.what == "regressor" || a.what == "autoencoder") ? 128 : 32;
  const std::int64_t T = stream ? 1 : a.frames > 0 ? a.frames : 64;
  Workload w = stream                  ? stream_step(gen)
               : a.what == "cleaner"   ? cleaner_step(B, T, gen)
               : a.what == "regressor" ? unet_step(B, T, false, gen)
               : a.what == "autoencoder" ? unet_step(B, T, true, gen)
                                       : layer_step(B, T, a.what == "lstm", gen);
  for (int i = 0; i < a.warmup; ++i) w.step();
  std::vector<double> seconds;
  for (int i = 0; i < a.repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    w.step();
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(seconds.begin(), seconds.begin() + seconds.size() / 2, seconds.end());
  const double median = seconds[seconds.size() / 2];
  // A streamed frame is the unit of `stream`: its median_s is per frame.
  const double per_unit = stream ? median / w.frames_per_step : median;
  const double fps = w.frames_per_step / median;
  if (a.json) {
    fmt::print("{}\n", JsonLine()
                           .field("name", a.what)
                           .field("threads", num_threads())
                           .field("batch", static_cast<long long>(B))
                           .field("frames", static_cast<long long>(T))
                           .field("median_s", per_unit)
                           .field("frames_per_s", fps)
                           .str());
  } else {
    const std::string shape = stream ? "one frame at batch 1" : fmt::format("batch {}, {} frames", B, T);
    fmt::print("{}: {}, {} thread{}: median {:.4g} ms {} ({} frames/s) over {} repeats\n", a.what, shape, num_threads(),
               num_threads() == 1 ? "" : "s", per_unit * 1e3, stream ? "per frame" : "per step", format_rate(fps),
               a.repeats);
  }
  return 0;
}

}  // namespace mograd
