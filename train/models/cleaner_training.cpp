#include "train/models/cleaner_training.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <numeric>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "optim/adam.h"
#include "optim/regularization.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "train/data/channel_match.h"
#include "train/io/checkpoint_config.h"
#include "train/data/windows.h"
#include "train/face/rig.h"
#include "train/loop/memory_budget.h"
#include "train/models/cleaner_step.h"

namespace mograd {
namespace {

constexpr const char* kModel = "cleaner";

// Windows of one length (the sequences of one frame rate, or of rates that round alike).
struct Bucket {
  std::int64_t length = 0;
  std::vector<Sequence> sequences;
  std::vector<Window> windows;
};

std::vector<Bucket> make_buckets(const std::vector<Sequence>& sequences, double seconds, double overlap) {
  std::map<std::int64_t, Bucket> by_length;
  for (const Sequence& s : sequences) {
    // In doubles first: --window 1e300 (or an fps of 1e19) would overflow llround, and a
    // window of under 2 frames (an fps of 1e-3) has no derivative to learn; both once gave
    // 2-frame windows silently.
    const double frames = seconds * s.fps;
    if (frames > static_cast<double>(s.frames())) continue;  // longer than the sequence: no window
    const std::int64_t length = std::llround(frames);
    if (length < 2)
      fail("[train cleaner] sequence {} at {} fps: a {} s window (--window) holds {:.3g} frames, expected at least 2",
           s.id, s.fps, seconds, frames);
    Bucket& b = by_length[length];
    b.length = length;
    b.sequences.push_back(s);
  }
  std::vector<Bucket> out;
  for (auto& [length, b] : by_length) {
    b.windows = make_windows(b.sequences, length, overlap);
    if (!b.windows.empty()) out.push_back(std::move(b));
  }
  return out;
}

// The memory the training plans for, bounded before the model is built
// (train/loop/memory_budget.h). Measured for the activations: 2.7 kB a frame of a window at
// 2 x LSTM(64) over 34 channels, 6.6 kB at LSTM(256); this estimate is about three times that.
void require_training_memory(const std::vector<Bucket>& buckets, const CleanerConfig& config,
                             const CleanerTrainOptions& options) {
  TrainingPlan plan{.who = "[train cleaner]",
                    .network = fmt::format("{} x LSTM({}) over {} inputs", config.layers, config.hidden,
                                           config.input_features()),
                    .chunks = options.chunks,
                    .window = fmt::format("--window {} s", options.window_seconds)};
  const auto H = static_cast<double>(config.hidden), L = static_cast<double>(config.layers);
  plan.parameters = 4 * H * (static_cast<double>(config.input_features()) + 2 * H + 2) + (L - 1) * 4 * H * (2 * H + 2) +
                    H * static_cast<double>(config.num_channels() * config.order);
  for (const Bucket& b : buckets) {
    const std::int64_t n = std::min<std::int64_t>(options.batch, static_cast<std::int64_t>(b.windows.size()));
    if (n * b.length > plan.windows * plan.frames) plan.windows = n, plan.frames = b.length;
  }
  plan.bytes_per_frame = 4.0 * (8.0 * L * H + 32.0 * static_cast<double>(config.num_channels()));
  require_training_fits(plan);
}

struct TimeMajorBatch {
  Tensor clean, noisy, dt;  // [T, B, M], [T, B, M], [T, B, 1]
  std::int64_t frames = 0;
};

TimeMajorBatch time_major(const Bucket& bucket, std::span<const Window> windows) {
  const Batch b = make_batch(bucket.sequences, windows, bucket.length);
  TimeMajorBatch t;
  t.clean = permute(b.clean, {1, 0, 2});
  t.noisy = permute(b.noisy, {1, 0, 2});
  t.dt = permute(b.dt, {1, 0, 2});
  t.frames = b.clean.shape()[0] * b.clean.shape()[1];
  return t;
}

// The MSE over every validation window (frames 1.., as the loss) of the model's estimate,
// or of the raw input when `model` is null.
double validation_mse(Cleaner* model, const std::vector<Bucket>& buckets) {
  NoGradGuard no_grad;
  if (model) model->eval();
  double se = 0.0, n = 0.0;
  for (const Bucket& b : buckets)
    for (std::span<const Window> w : batch_ranges(b.windows, 64)) {
      const TimeMajorBatch batch = time_major(b, w);
      const Tensor est = model ? model->forward(batch.noisy, batch.dt).estimate.value() : batch.noisy;
      const std::int64_t T = est.shape()[0];
      const Tensor e = sub(slice(est, 0, 1, T), slice(batch.clean, 0, 1, T));
      se += sum_all(square(e)).item();
      n += static_cast<double>(e.numel());
    }
  if (model) model->train();
  return n > 0 ? se / n : NAN;
}

// Everything the resumed checkpoint holds is checked before the first step: its channels
// against the dataset's (as eval pairs them), its weights and optimizer state.
void restore(const Checkpoint& c, Cleaner& model, Optimizer& opt, Generator& gen, const std::string& path,
             const Dataset& ds, const std::string& data_path) {
  require_same_channels(CleanerConfig::read_from(c.config, path).channels, path, ds.channels, data_path);
  load_weights(model, c, path);
  load_optimizer_state(opt, c.optimizer, path);
  require_step_of(c, opt, path);
  if (!c.rng) fail("{}: no generator state to resume from", path);
  gen.set_state(*c.rng);
}

}  // namespace

std::vector<Sequence> cleaner_sequences(const Dataset& ds, const std::string& split, const std::string& group) {
  const bool group_exists = std::any_of(ds.sequences.begin(), ds.sequences.end(),
                                        [&](const Sequence& s) { return s.group == group; });
  std::vector<Sequence> out;
  for (const Sequence& s : ds.sequences)
    if (s.noisy.defined() && (split.empty() || s.split == split) && (group.empty() || !group_exists || s.group == group))
      out.push_back(s);
  return out;
}

DistanceMap loss_distance_map(const Dataset& ds) {
  if (!ds.rig) return {};
  return Rig::from_data(*ds.rig, ds.channels).distance_map(kRoleLoss);
}

TrainedCleaner load_trained_cleaner(const std::string& path, Generator& gen) {
  const Checkpoint c = load_checkpoint(path, kModel);
  CleanerConfig config = CleanerConfig::read_from(c.config, path);
  const std::string what = fmt::format("{}: config declares a cleaner of {} x LSTM({}) over {} channels", path,
                                       config.layers, config.hidden, config.num_channels());
  auto model = build_under_budget(c, what, [&] { return std::make_shared<Cleaner>(std::move(config), gen); });
  load_weights(*model, c, path);
  model->eval();
  const bool has_window = c.config.find("train.window_seconds") != c.config.end();
  return {model, has_window ? config_real(c.config, "train.window_seconds", path, 1e-3, 1e6, "seconds > 0") : NAN};
}

std::shared_ptr<Cleaner> load_cleaner(const std::string& path, Generator& gen) { return load_trained_cleaner(path, gen).model; }

CleanerTrainResult train_cleaner(const Dataset& ds, const std::string& group, const CleanerConfig& config,
                                 const CleanerTrainOptions& options) {
  if (config.channels != ds.channels) fail("[train cleaner] the model's channels are not the dataset's");
  const std::vector<Sequence> train = cleaner_sequences(ds, "train", group), val = cleaner_sequences(ds, "val", group);
  if (train.empty()) fail("[train cleaner] no training sequences with a noisy track (split 'train'{})",
                          group.empty() ? "" : fmt::format(", group '{}'", group));
  if (val.empty()) fail("[train cleaner] no validation sequences with a noisy track (split 'val')");
  const std::vector<Bucket> train_buckets = make_buckets(train, options.window_seconds, options.overlap);
  const std::vector<Bucket> val_buckets = make_buckets(val, options.window_seconds, 0.0);
  if (train_buckets.empty() || val_buckets.empty())
    fail("[train cleaner] every sequence is shorter than a {} s window", options.window_seconds);
  require_training_memory(train_buckets, config, options);
  const DistanceMap loss_distances = loss_distance_map(ds);

  Generator gen(options.seed);
  Cleaner model(config, gen);
  Adam opt(model.named_parameters(), AdamOptions{.lr = options.lr});
  TrainingRun run(kModel, options.run);
  if (run.resumed()) {
    restore(*run.resumed(), model, opt, gen, TrainingRun::last_path(options.run.out), ds, options.run.data);
  } else {
    model.fit_normalisation(train);
    model.start_from_the_input();
  }
  model.train();
  CleanerStep step(model, options.chunks);
  const double raw_val = validation_mse(nullptr, val_buckets);
  run.progress().line(fmt::format("{} training windows in {} lengths, {} validation windows (raw input's MSE {:.6f})",
                                  std::accumulate(train_buckets.begin(), train_buckets.end(), std::size_t{0},
                                                  [](std::size_t n, const Bucket& b) { return n + b.windows.size(); }),
                                  train_buckets.size(),
                                  std::accumulate(val_buckets.begin(), val_buckets.end(), std::size_t{0},
                                                  [](std::size_t n, const Bucket& b) { return n + b.windows.size(); }),
                                  raw_val));
  run.set_val_reference("raw input", raw_val);

  std::map<std::string, std::string> saved_config;
  config.write_to(saved_config);
  saved_config["train.window_seconds"] = fmt::format("{}", options.window_seconds);
  saved_config["train.batch"] = std::to_string(options.batch);
  saved_config["train.group"] = group;
  saved_config["train.seed"] = std::to_string(options.seed);

  while (run.next_epoch()) {
    std::vector<std::pair<const Bucket*, std::span<const Window>>> batches;
    std::vector<std::vector<Window>> shuffled(train_buckets.size());
    for (std::size_t i = 0; i < train_buckets.size(); ++i) {
      shuffled[i] = train_buckets[i].windows;
      shuffle_windows(shuffled[i], gen);
      for (std::span<const Window> w : batch_ranges(shuffled[i], static_cast<std::size_t>(options.batch)))
        batches.emplace_back(&train_buckets[i], w);
    }
    for (std::size_t i = batches.size(); i > 1; --i) std::swap(batches[i - 1], batches[gen.below(i)]);
    if (options.max_batches_per_epoch > 0 && batches.size() > static_cast<std::size_t>(options.max_batches_per_epoch))
      batches.resize(options.max_batches_per_epoch);

    double sum_loss = 0, sum_mse = 0, sum_der = 0, sum_dis = 0, nb = 0;  // over the batches stepped
    for (std::size_t i = 0; i < batches.size(); ++i) {
      const TimeMajorBatch b = time_major(*batches[i].first, batches[i].second);
      opt.zero_grad();
      const CleanerStepLoss loss = step.backward(b.clean, b.noisy, b.dt, loss_distances, options.loss, gen);
      const double total = loss.total;
      const auto batch = static_cast<std::int64_t>(i + 1);
      if (run.step_ok(batch, {{"loss", total}, {"mse", loss.mse}, {"der", loss.der}, {"dis", loss.dis}}, opt.parameters())) {
        if (options.clip_grad > 0) clip_grad_norm(opt.parameters(), options.clip_grad);
        opt.step();
        sum_loss += total;
        sum_mse += loss.mse;
        sum_der += loss.der;
        sum_dis += loss.dis;
        nb += 1;
      }
      if (!run.batch_done(batch, static_cast<std::int64_t>(batches.size()), b.frames, total)) break;
    }
    const double val = validation_mse(&model, val_buckets);
    Checkpoint snapshot;
    snapshot.config = saved_config;
    snapshot.weights = model.state_dict();
    snapshot.optimizer = opt.state_dict();
    snapshot.step = opt.steps();
    snapshot.rng = gen.state();
    run.epoch_done({{"loss", sum_loss / nb}, {"mse", sum_mse / nb}, {"der", sum_der / nb}, {"dis", sum_dis / nb}}, val,
                   std::move(snapshot));
  }
  return {run.best_val(), raw_val, run.best_epoch(), run.epoch(), run.seconds()};
}

}  // namespace mograd
