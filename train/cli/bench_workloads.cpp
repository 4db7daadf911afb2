#include "train/cli/bench_workloads.h"

#include <memory>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "layers/conv.h"
#include "layers/gru.h"
#include "layers/losses.h"
#include "layers/lstm.h"
#include "layers/unet.h"
#include "optim/adam.h"
#include "optim/regularization.h"
#include "tensor/error.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"
#include "tensor/parallel.h"
#include "train/cli/bench_flops.h"
#include "train/face/rig.h"
#include "train/models/cleaner_step.h"
#include "train/models/cleaner_training.h"
#include "train/models/cleaner_stream.h"
#include "train/models/editing_system.h"
#include "train/models/inpaint_apply.h"
#include "train/models/inpaint_training.h"
#include "train/models/regressor.h"

namespace mograd {
namespace {

// Uniform values in [0, 1): blendshape-like inputs (timing does not depend on them).
Tensor uniform(const Shape& shape, Generator& gen) {
  Tensor t = Tensor::empty(shape);
  float* v = t.data<float>();
  for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform());
  return t;
}

CleanerConfig cleaner_config(const Rig& rig, std::int64_t layers, RecurrentCellKind cell) {
  CleanerConfig c{.channels = rig.channel_names()};
  c.layers = layers;
  c.cell = cell;
  return c;
}

Workload cleaner_step(std::int64_t B, std::int64_t T, std::int64_t layers, RecurrentCellKind cell, Generator& gen) {
  const Rig rig = standard_rig();
  const CleanerConfig config = cleaner_config(rig, layers, cell);
  auto model = std::make_shared<Cleaner>(config, gen);
  auto opt = std::make_shared<Adam>(model->named_parameters());
  const std::int64_t M = rig.num_channels();
  const Tensor clean = uniform({T, B, M}, gen), noisy = uniform({T, B, M}, gen);
  const Tensor dt = Tensor::full({T, B, 1}, 1.0 / 60.0);
  const DistanceMap loss_distances = rig.distance_map(kRoleLoss);
  model->train();
  // What `mograd train cleaner` runs: the batch in the training's default chunks.
  auto step = std::make_shared<CleanerStep>(*model, CleanerTrainOptions{}.chunks);
  auto dropout = std::make_shared<Generator>(gen.next_u64());
  return {.step = [model, opt, step, dropout, clean, noisy, dt, loss_distances] {  // the step refers to the model: keep both alive
            opt->zero_grad();
            step->backward(clean, noisy, dt, loss_distances, {}, *dropout);
            clip_grad_norm(opt->parameters(), 1.0);
            opt->step();
          },
          .frames_per_step = static_cast<double>(B * T),
          .params = model->parameter_count(),
          .flops = kBackwardFactor * cleaner_forward_flops(config, B, T)};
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
  // The frozen regressor of stage 2 runs forward only.
  const double regressor_flops = unet_forward_flops(controls, outputs, options, B, T);
  return {.step = [=] {
            Var out = regressor->forward(Var(x));
            if (autoencoder) out = ae->forward(out);
            opt->zero_grad();
            backward(mse_loss(out, Var(y)));
            opt->step();
          },
          .frames_per_step = static_cast<double>(B * T),
          .params = regressor->parameter_count() + (autoencoder ? ae->parameter_count() : 0),
          .flops = autoencoder ? regressor_flops + kBackwardFactor * unet_forward_flops(outputs, outputs, options, B, T)
                               : kBackwardFactor * regressor_flops};
}

InpaintConfig inpaint_config(const Rig& rig, std::int64_t frames, std::int64_t layers, RecurrentCellKind cell) {
  InpaintConfig c{.channels = rig.channel_names()};
  c.frames = frames;
  c.layers = layers;
  c.cell = cell;
  // train_inpaint fits the critic's distance scale (never exactly 1): so that the critic
  // scales its distance columns here too, a scale of that size.
  c.distance_scale = 0.25;
  return c;
}

Workload inpaint_step(std::int64_t B, std::int64_t T, std::int64_t layers, RecurrentCellKind cell, Generator& gen) {
  const Rig rig = standard_rig();
  const InpaintConfig config = inpaint_config(rig, T, layers, cell);
  auto g = std::make_shared<InpaintGenerator>(config, gen);
  auto d = std::make_shared<InpaintDiscriminator>(config, gen);
  auto opt_g = std::make_shared<Adam>(g->named_parameters());  // lr 1e-3, as train_inpaint
  auto opt_d = std::make_shared<Adam>(d->named_parameters());
  Batch batch;
  batch.clean = uniform({B, T, rig.num_channels()}, gen);
  const Tensor mask = random_frame_mask(B, T, gen);
  auto in = std::make_shared<InpaintInputs>(
      make_inpaint_inputs(InpaintGuide::none, batch, mask, DistanceMap(), kInpaintFps, gen));
  const DistanceMap loss_distances = rig.distance_map(kRoleLoss);
  auto penalty_gen = std::make_shared<Generator>(2);
  return {.step = [=] { inpaint_iteration(*g, *d, *opt_g, *opt_d, *in, batch.clean, loss_distances, {}, *penalty_gen); },
          .frames_per_step = static_cast<double>(B * T),
          .params = g->parameter_count() + d->parameter_count(),
          .flops = inpaint_iteration_flops(config, B)};
}

// One layer of `name` (lstm, gru, conv1d) C -> C.
Workload layer_step(const std::string& name, std::int64_t B, std::int64_t T, std::int64_t L, std::int64_t C,
                    std::int64_t K, Generator& gen) {
  std::shared_ptr<UnaryModule> layer;
  const double rows = static_cast<double>(B * T);
  double forward = 0;
  if (name == "lstm") {
    layer = std::make_shared<LSTM>(C, C, gen, LSTMOptions{.num_layers = L});
    forward = static_cast<double>(L) * lstm_flops(rows, C, C);
  } else if (name == "gru") {
    layer = std::make_shared<GRU>(C, C, gen, GRUOptions{.num_layers = L});
    forward = static_cast<double>(L) * gru_flops(rows, C, C);
  } else {
    layer = std::make_shared<Conv1D>(C, C, K, gen, Conv1DOptions{.padding = (K - 1) / 2});
    forward = conv1d_flops(B, T + 2 * ((K - 1) / 2) - K + 1, C, C, K);
  }
  Var x(uniform({B, T, C}, gen), true);
  return {.step = [=]() mutable {
            x.zero_grad();
            for (Var& p : layer->parameters()) p.zero_grad();
            backward(sum(layer->forward(x)));
          },
          .frames_per_step = static_cast<double>(B * T),
          .params = layer->parameter_count(),
          .flops = kBackwardFactor * forward};
}

Workload stream_step(std::int64_t layers, WeightFormat weights, RecurrentCellKind cell, Generator& gen) {
  const Rig rig = standard_rig();
  const CleanerConfig config = cleaner_config(rig, layers, cell);
  Cleaner model(config, gen);
  for (auto& [name, p] : model.named_parameters()) {  // trained-like weights (the output starts at 0)
    Tensor t = p.value();
    float* v = t.data<float>();
    for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform(-0.05, 0.05));
  }
  // Each frame split over the threads: what --threads buys a live stream.
  auto stream = std::make_shared<CleanerStream>(model, weights, num_threads());
  auto frame = std::make_shared<std::vector<float>>(rig.num_channels(), 0.3f);
  constexpr int kFrames = 1000;
  return {.step = [stream, frame] {  // the stream holds a copy of the weights
            for (int n = 0; n < kFrames; ++n) {
              (*frame)[n % frame->size()] = 0.3f + 0.01f * static_cast<float>(n % 5);
              stream->step(*frame, 1.0 / 60.0);
            }
          },
          .frames_per_step = kFrames,
          .units_per_step = kFrames,
          .params = model.parameter_count(),
          .flops = cleaner_forward_flops(config, 1, 2)};  // one loop step at batch 1
}

Workload edit_inference(std::int64_t T, Generator& gen) {
  const Rig rig = standard_rig();
  Sequence take;  // the layout's statistics and the edited take
  take.clean = uniform({T, rig.num_channels()}, gen);
  auto system = std::make_shared<EditingSystem>(make_editing_layout(rig, {take}), EditingConfig{}, gen);
  const Tensor distances = system->layout().measure(take.clean);
  Workload w{.step = [=] { system->animate(distances, EditingMethod::ours); }, .frames_per_step = static_cast<double>(T)};
  for (const GroupLayout& g : system->layout().groups) {  // ours: the stacked regressor, then the autoencoder
    auto& editor = dynamic_cast<GroupEditor&>(system->net(g.group));
    const UNetOptions& o = editor.autoencoder().options();
    const std::int64_t m = editor.length_multiple(), padded = (T + m - 1) / m * m;
    const auto controls = static_cast<std::int64_t>(g.controls.size()), outputs = static_cast<std::int64_t>(g.channels.size());
    w.params += editor.stacked_regressor().parameter_count() + editor.autoencoder().parameter_count();
    w.flops += unet_forward_flops(controls, outputs, o, 1, padded) + unet_forward_flops(outputs, outputs, o, 1, padded);
  }
  return w;
}

Workload inpaint_inference(std::int64_t T, std::int64_t layers, RecurrentCellKind cell, Generator& gen) {
  const Rig rig = standard_rig();
  const InpaintConfig config = inpaint_config(rig, 200, layers, cell);  // the generator runs on any length
  auto g = std::make_shared<InpaintGenerator>(config, gen);
  g->eval();
  const Tensor take = uniform({T, rig.num_channels()}, gen);
  const std::vector<FrameGap> gaps{{.begin = T / 4, .end = 3 * T / 4}};
  return {.step = [=] { inpaint_take(*g, take, gaps, Tensor(), 1); },
          .frames_per_step = static_cast<double>(T),
          .params = g->parameter_count(),
          .flops = generator_forward_flops(config, 1, T)};
}

Workload gemm(std::int64_t n, Generator& gen) {
  const Tensor a = uniform({n, n}, gen), b = uniform({n, n}, gen);
  return {.step = [=] { matmul(a, b); },
          .frames_per_step = static_cast<double>(n),
          .flops = 2.0 * static_cast<double>(n) * static_cast<double>(n) * static_cast<double>(n)};
}

struct Defaults {
  std::int64_t batch, frames, layers;  // batch or frames 0: fixed (not a size of the workload)
};

Defaults defaults_of(const std::string& name) {
  if (name == "cleaner") return {32, 64, 2};
  if (name == "regressor" || name == "autoencoder") return {128, 64, 0};
  if (name == "inpaint") return {32, 200, 2};
  if (name == "lstm" || name == "gru") return {32, 64, 1};
  if (name == "conv1d") return {32, 64, 0};
  if (name == "stream") return {0, 0, 2};
  if (name == "edit-infer") return {0, 202, 0};
  if (name == "inpaint-infer") return {0, 200, 2};
  if (name == "gemm") return {0, 1024, 0};
  fail("[bench] unknown workload '{}'", name);
}

}  // namespace

const std::vector<std::string>& workload_names() {
  static const std::vector<std::string> names{"cleaner", "regressor", "autoencoder", "inpaint",       "lstm", "gru",
                                              "conv1d",  "stream",    "edit-infer",  "inpaint-infer", "gemm"};
  return names;
}

WorkloadSize resolve_workload_size(const std::string& name, const WorkloadSize& size) {
  const Defaults d = defaults_of(name);
  auto resolve = [&](std::int64_t given, std::int64_t fallback, const char* option) {
    if (given > 0 && fallback == 0) fail("[bench] {} does not apply to {}", option, name);
    return given > 0 ? given : fallback;
  };
  WorkloadSize r = size;
  r.batch = resolve(size.batch, d.batch, "--batch");
  r.frames = resolve(size.frames, d.frames, "--frames");
  r.layers = resolve(size.layers, d.layers, "--layers");
  if (size.weights != WeightFormat::f32 && name != "stream") fail("[bench] --bf16 applies to stream only");
  const bool model_with_cells = name == "cleaner" || name == "stream" || name == "inpaint" || name == "inpaint-infer";
  if (size.cell != RecurrentCellKind::lstm && !model_with_cells)
    fail("[bench] --cell applies to cleaner, stream, inpaint and inpaint-infer (gru is a layer of its own)");
  const bool layer = name == "lstm" || name == "gru" || name == "conv1d";
  if (size.width > 0 && !layer) fail("[bench] --hidden and --channels apply to lstm, gru and conv1d only");
  if (size.kernel > 0 && name != "conv1d") fail("[bench] --kernel applies to conv1d only");
  r.width = layer ? (size.width > 0 ? size.width : 128) : 0;
  r.kernel = name == "conv1d" ? (size.kernel > 0 ? size.kernel : 3) : 0;
  if (name == "conv1d" && r.frames < r.kernel)
    fail("[bench] conv1d needs at least --kernel ({}) frames, got {}", r.kernel, r.frames);
  if (name == "inpaint" && r.frames < 16) fail("[bench] inpaint needs at least 16 frames (the critic halves them 4 times)");
  return r;
}

Workload make_workload(const std::string& name, const WorkloadSize& size, Generator& gen) {
  const WorkloadSize r = resolve_workload_size(name, size);
  const std::int64_t B = r.batch, T = r.frames, L = r.layers, width = r.width, kernel = r.kernel;
  const RecurrentCellKind cell = r.cell;
  Workload w = name == "cleaner"         ? cleaner_step(B, T, L, cell, gen)
               : name == "regressor"     ? unet_step(B, T, false, gen)
               : name == "autoencoder"   ? unet_step(B, T, true, gen)
               : name == "inpaint"       ? inpaint_step(B, T, L, cell, gen)
               : name == "stream"        ? stream_step(L, r.weights, cell, gen)
               : name == "edit-infer"    ? edit_inference(T, gen)
               : name == "inpaint-infer" ? inpaint_inference(T, L, cell, gen)
               : name == "gemm"          ? gemm(T, gen)
                                         : layer_step(name, B, T, L, width, kernel, gen);
  w.batch = B > 0 ? B : 1;
  w.frames = T > 0 ? T : 1;
  w.layers = L;
  w.cell = name == "gru" ? RecurrentCellKind::gru : name == "lstm" ? RecurrentCellKind::lstm : cell;
  w.width = width;
  w.kernel = kernel;
  return w;
}

}  // namespace mograd
