#include "train/models/nonrecurrent.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <limits>
#include <numeric>

#include "autograd/engine.h"
#include "layers/activations.h"
#include "layers/linear.h"
#include "layers/losses.h"
#include "layers/sequential.h"
#include "optim/adam.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"
#include "train/data/windows.h"
#include "train/io/checkpoint.h"
#include "train/io/checkpoint_config.h"
#include "train/models/derivatives.h"

namespace mograd {
namespace {

constexpr std::int64_t K = kBaselineOrder;
constexpr const char* kFcModel = "fc_baseline";

enum class Difference { backward, forward };

// Orders 0..K of a [T, C] track (d[k] [T, C]), in float64: order 4 at 240 fps divides by
// Δt⁴ ≈ 3·10⁻¹⁰, and a float32 cascade would lose about 2½ digits per order to
// cancellation. The edge frame whose neighbour is outside the track repeats it: its
// derivatives are 0.
std::vector<Tensor> derivative_orders(const Tensor& track, const Tensor& dt, Difference dir) {
  const std::int64_t T = track.shape()[0];
  const Tensor step = dt.reshape({T, 1});
  std::vector<Tensor> d{track.to(Dtype::f64)};
  for (std::int64_t k = 1; k <= K; ++k) {
    const Tensor& prev = d.back();
    if (T < 2) d.push_back(Tensor::zeros(prev.shape(), Dtype::f64));
    else if (dir == Difference::backward) d.push_back(backward_difference(prev, step));
    else d.push_back(pad(forward_difference(prev, step), 0, 0, 1));
  }
  return d;
}

const Tensor& checked_track(const Sequence& s, const Tensor& track, const char* name, const char* who) {
  if (!track.defined()) fail("[{}] sequence '{}' has no {} track", who, s.id, name);
  if (track.rank() != 2 || track.shape()[0] < 1)
    fail("[{}] sequence '{}': the {} track should be [T, C] with T ≥ 1, got {}", who, s.id, name, track.shape().str());
  return track;
}

// The k = 1 columns (c·K) of a [T, C·K] derivative matrix → [T, C].
Tensor first_order_columns(const Tensor& derivatives) {
  const std::int64_t T = derivatives.shape()[0], C = derivatives.shape()[1] / K;
  Tensor out = Tensor::empty(Shape{T, C});
  const float* src = derivatives.data<float>();
  float* dst = out.data<float>();
  for (std::int64_t n = 0; n < T; ++n)
    for (std::int64_t c = 0; c < C; ++c) dst[n * C + c] = src[(n * C + c) * K];
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Tensor nonrecurrent_features(const Sequence& s) {
  const Tensor& noisy = checked_track(s, s.noisy, "noisy", "nonrecurrent_features");
  const std::int64_t T = noisy.shape()[0], C = noisy.shape()[1];
  const std::vector<Tensor> d = derivative_orders(noisy, frame_deltas(s), Difference::backward);
  Tensor out = Tensor::empty(Shape{T, C * kFeaturesPerChannel});
  float* o = out.data<float>();
  for (std::int64_t n = 0; n < T; ++n) {
    const std::int64_t prev = std::max<std::int64_t>(n - 1, 0);
    for (std::int64_t c = 0; c < C; ++c) {
      float* f = o + (n * C + c) * kFeaturesPerChannel;
      f[0] = static_cast<float>(d[0].data<double>()[n * C + c]);
      for (std::int64_t k = 1; k <= K; ++k) {
        f[k] = static_cast<float>(d[k].data<double>()[n * C + c]);
        f[K + k] = static_cast<float>(d[k].data<double>()[prev * C + c]);
      }
    }
  }
  return out;
}

Tensor nonrecurrent_targets(const Sequence& s) {
  const Tensor& clean = checked_track(s, s.clean, "clean", "nonrecurrent_targets");
  const std::int64_t T = clean.shape()[0], C = clean.shape()[1];
  const std::vector<Tensor> d = derivative_orders(clean, frame_deltas(s), Difference::forward);
  Tensor out = Tensor::empty(Shape{T, C * K});
  float* o = out.data<float>();
  for (std::int64_t i = 0; i < T * C; ++i)
    for (std::int64_t k = 1; k <= K; ++k) o[i * K + k - 1] = static_cast<float>(d[k].data<double>()[i]);
  return out;
}

Tensor blend_first_derivative(const Tensor& noisy, const Tensor& first_derivative, const Tensor& dt, double alpha) {
  if (noisy.rank() != 2) fail("[blend] expected the noisy track [T, C], got {}", noisy.shape().str());
  check_same_shape(noisy, first_derivative, "blend");
  const std::int64_t T = noisy.shape()[0], C = noisy.shape()[1];
  if (dt.rank() != 1 || dt.shape()[0] != T || dt.dtype() != Dtype::f64)
    fail("[blend] expected dt [{}] float64 (frame_deltas), got {} {}", T, dt.shape().str(), dtype_name(dt.dtype()));
  if (!(alpha >= 0.0 && alpha <= 1.0)) fail("[blend] alpha must be in [0, 1], got {}", alpha);
  const std::vector<double> x = noisy.to_vector(), d = first_derivative.to_vector();
  const double* step = dt.data<double>();
  Tensor out = Tensor::empty(Shape{T, C});
  float* o = out.data<float>();
  for (std::int64_t c = 0; c < C; ++c) {
    double r = x[c];
    o[c] = static_cast<float>(r);
    for (std::int64_t n = 0; n + 1 < T; ++n) {
      r = alpha * (r + step[n] * d[n * C + c]) + (1.0 - alpha) * x[(n + 1) * C + c];
      o[(n + 1) * C + c] = static_cast<float>(r);
    }
  }
  return out;
}

Tensor clip_unit(const Tensor& x) { return clamp(x, 0.0, 1.0); }

std::vector<Sequence> augment_by_resampling(const std::vector<Sequence>& sequences) {
  std::vector<Sequence> out;
  out.reserve(sequences.size() * 3);
  for (const Sequence& s : sequences) {
    if (!(s.fps > 0)) fail("[augment] sequence '{}' has no frame rate to resample from", s.id);
    out.push_back(s);
    out.push_back(resample(s, 2.0 * s.fps));
    out.push_back(resample(s, 0.5 * s.fps));
  }
  return out;
}

ColumnStats ColumnStats::fit(const Tensor& rows) {
  if (rows.rank() != 2 || rows.shape()[0] < 1) fail("[ColumnStats] expected rows [N ≥ 1, F], got {}", rows.shape().str());
  const std::int64_t N = rows.shape()[0], F = rows.shape()[1];
  const float* x = rows.data<float>();
  // Two passes (mean, then squared deviations): exact enough whatever the columns' offsets.
  std::vector<double> mean(static_cast<std::size_t>(F), 0.0), var(static_cast<std::size_t>(F), 0.0);
  for (std::int64_t i = 0; i < N; ++i)
    for (std::int64_t j = 0; j < F; ++j) mean[j] += x[i * F + j];
  for (double& m : mean) m /= static_cast<double>(N);
  for (std::int64_t i = 0; i < N; ++i)
    for (std::int64_t j = 0; j < F; ++j) var[j] += (x[i * F + j] - mean[j]) * (x[i * F + j] - mean[j]);
  ColumnStats s{Tensor::empty(Shape{F}), Tensor::empty(Shape{F})};
  for (std::int64_t j = 0; j < F; ++j) {
    const double sd = std::sqrt(var[j] / static_cast<double>(N));
    if (!std::isfinite(mean[j]) || !std::isfinite(sd)) fail("[ColumnStats] column {} holds values that are not finite", j);
    s.mean.data<float>()[j] = static_cast<float>(mean[j]);
    s.std.data<float>()[j] = static_cast<float>(sd > 1e-12 ? sd : 1.0);
  }
  return s;
}

void ColumnStats::standardize(Tensor& rows) const {
  const std::int64_t F = mean.numel();
  if (rows.rank() != 2 || rows.shape()[1] != F) fail("[ColumnStats] expected rows [N, {}], got {}", F, rows.shape().str());
  float* x = rows.data<float>();
  const float *m = mean.data<float>(), *s = std.data<float>();
  for (std::int64_t i = 0; i < rows.numel(); ++i) x[i] = (x[i] - m[i % F]) / s[i % F];
}

void ColumnStats::destandardize(Tensor& rows) const {
  const std::int64_t F = mean.numel();
  if (rows.rank() != 2 || rows.shape()[1] != F) fail("[ColumnStats] expected rows [N, {}], got {}", F, rows.shape().str());
  float* x = rows.data<float>();
  const float *m = mean.data<float>(), *s = std.data<float>();
  for (std::int64_t i = 0; i < rows.numel(); ++i) x[i] = x[i] * s[i % F] + m[i % F];
}

RowSample sample_rows(const std::vector<Sequence>& sequences, std::int64_t rows_per_frame, std::int64_t budget,
                      Generator& gen, const RowMaker& make_rows) {
  if (budget < 1) fail("[sample_rows] the row budget must be positive, got {}", budget);
  std::int64_t total = 0;
  for (const Sequence& s : sequences) total += s.frames() * rows_per_frame;
  if (total == 0) fail("[sample_rows] the {} sequences hold no frames", sequences.size());
  const std::int64_t n = std::min(budget, total);
  RowSample out;
  std::int64_t seen = 0, kept = 0;
  for (const Sequence& s : sequences) {
    Tensor x, y;
    make_rows(s, x, y);
    const std::int64_t R = s.frames() * rows_per_frame;
    if (x.shape()[0] != R || y.shape()[0] != R)
      fail("[sample_rows] sequence '{}' gave {} and {} rows, expected {}", s.id, x.shape()[0], y.shape()[0], R);
    if (!out.x.defined()) {
      out.x = Tensor::empty(Shape{n, x.shape()[1]});
      out.y = Tensor::empty(Shape{n, y.shape()[1]});
    }
    const std::int64_t F = out.x.shape()[1], G = out.y.shape()[1];
    if (x.shape()[1] != F || y.shape()[1] != G)
      fail("[sample_rows] sequence '{}' gave rows of {} and {} columns, the others {} and {}", s.id, x.shape()[1],
           y.shape()[1], F, G);
    for (std::int64_t r = 0; r < R; ++r, ++seen) {
      // Algorithm S: keep this row with probability (still needed) / (still unseen).
      if (static_cast<double>(total - seen) * gen.uniform() >= static_cast<double>(n - kept)) continue;
      std::memcpy(out.x.data<float>() + kept * F, x.data<float>() + r * F, sizeof(float) * F);
      std::memcpy(out.y.data<float>() + kept * G, y.data<float>() + r * G, sizeof(float) * G);
      ++kept;
    }
  }
  return out;
}

std::int64_t check_baseline_sequences(const std::vector<Sequence>& sequences, const char* who) {
  if (sequences.empty()) fail("[{}] no sequences", who);
  std::int64_t C = -1;
  for (const Sequence& s : sequences) {
    checked_track(s, s.clean, "clean", who);
    checked_track(s, s.noisy, "noisy", who);
    if (s.noisy.shape() != s.clean.shape())
      fail("[{}] sequence '{}': noisy {} and clean {} differ", who, s.id, s.noisy.shape().str(), s.clean.shape().str());
    if (C >= 0 && s.clean.shape()[1] != C) fail("[{}] sequence '{}' has {} channels, the others {}", who, s.id, s.clean.shape()[1], C);
    C = s.clean.shape()[1];
  }
  return C;
}

// --- FC -------------------------------------------------------------------------------

// The MLP on standardised rows, and the statistics that standardise them as buffers (so a
// checkpoint carries them and loading checks their sizes).
class FcNet : public Module {
 public:
  FcNet(std::int64_t channels, std::int64_t hidden, std::int64_t hidden_layers, Generator& gen)
      : channels_(channels), hidden_(hidden), hidden_layers_(hidden_layers) {
    if (channels < 1 || hidden < 1 || hidden_layers < 1)
      fail("[FcBaseline] channels, hidden units and hidden layers must be positive, got {}, {}, {}", channels, hidden,
           hidden_layers);
    const std::int64_t in = channels * kFeaturesPerChannel, out = channels * K;
    mlp_ = register_module("mlp", std::make_shared<Sequential>());
    std::int64_t width = in;
    for (std::int64_t l = 0; l < hidden_layers; ++l, width = hidden) {
      mlp_->emplace<Linear>(width, hidden, gen);
      mlp_->emplace<ELU>();
    }
    mlp_->emplace<Linear>(width, out, gen);
    feature_stats_ = {register_buffer("feature_mean", Tensor::zeros(Shape{in})), register_buffer("feature_std", Tensor::ones(Shape{in}))};
    target_stats_ = {register_buffer("target_mean", Tensor::zeros(Shape{out})), register_buffer("target_std", Tensor::ones(Shape{out}))};
  }
  std::string describe() const override {
    return fmt::format("FcNet({} channels, {} x {} ELU)", channels_, hidden_layers_, hidden_);
  }

  Var forward(const Var& standardized) { return mlp_->forward(standardized); }

  void set_stats(const ColumnStats& features, const ColumnStats& targets) {
    feature_stats_.mean.copy_from(features.mean);
    feature_stats_.std.copy_from(features.std);
    target_stats_.mean.copy_from(targets.mean);
    target_stats_.std.copy_from(targets.std);
  }

  // Raw features [N, C·(1+2K)] → raw derivatives [N, C·K].
  Tensor predict(const Tensor& features) {
    NoGradGuard no_grad;
    eval();
    Tensor x = features.clone();
    feature_stats_.standardize(x);
    Tensor y = forward(Var(x)).value();
    target_stats_.destandardize(y);
    return y;
  }

  // L_der on standardised rows, without recording a graph.
  double loss(const RowSample& rows) {
    NoGradGuard no_grad;
    eval();
    return mse_loss(forward(Var(rows.x)), Var(rows.y)).item();
  }

  std::int64_t channels() const { return channels_; }
  std::int64_t hidden() const { return hidden_; }
  std::int64_t hidden_layers() const { return hidden_layers_; }

 private:
  std::int64_t channels_, hidden_, hidden_layers_;
  std::shared_ptr<Sequential> mlp_;
  ColumnStats feature_stats_, target_stats_;  // share the buffers' storage
};

FcBaseline::FcBaseline(std::unique_ptr<FcNet> net, double alpha) : net_(std::move(net)), alpha_(alpha) {}
FcBaseline::FcBaseline(FcBaseline&&) noexcept = default;
FcBaseline& FcBaseline::operator=(FcBaseline&&) noexcept = default;
FcBaseline::~FcBaseline() = default;

FcBaseline FcBaseline::train(const std::vector<Sequence>& train, const std::vector<Sequence>& val, const FcOptions& o,
                             const BaselineProgressFn& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (o.batch < 1 || o.epochs < 1 || !(o.lr > 0))
    fail("[FcBaseline] batch, epochs and lr must be positive, got {}, {}, {}", o.batch, o.epochs, o.lr);
  const std::int64_t C = check_baseline_sequences(train, "FcBaseline");
  if (check_baseline_sequences(val, "FcBaseline") != C) fail("[FcBaseline] validation sequences do not have {} channels", C);

  Generator gen(o.seed);
  const RowMaker frame_rows = [](const Sequence& s, Tensor& x, Tensor& y) {
    x = nonrecurrent_features(s);
    y = nonrecurrent_targets(s);
  };
  RowSample rows = sample_rows(augment_by_resampling(train), 1, o.max_train_rows, gen, frame_rows);
  RowSample held = sample_rows(val, 1, o.max_val_rows, gen, frame_rows);
  const ColumnStats fs = ColumnStats::fit(rows.x), ts = ColumnStats::fit(rows.y);
  for (RowSample* r : {&rows, &held}) {
    fs.standardize(r->x);
    ts.standardize(r->y);
  }

  auto net = std::make_unique<FcNet>(C, o.hidden, o.hidden_layers, gen);
  net->set_stats(fs, ts);
  Adam opt(net->named_parameters(), AdamOptions{.lr = o.lr});
  const std::int64_t N = rows.x.shape()[0];
  std::vector<std::int64_t> order(static_cast<std::size_t>(N));
  std::iota(order.begin(), order.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  StateDict best_state;
  for (std::int64_t epoch = 1; epoch <= o.epochs; ++epoch) {
    net->train();
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[gen.below(i)]);
    double loss_sum = 0.0;
    for (std::int64_t b = 0; b < N; b += o.batch) {
      const std::vector<std::int64_t> idx(order.begin() + b, order.begin() + std::min(N, b + o.batch));
      opt.zero_grad();
      Var loss = mse_loss(net->forward(Var(index_select(rows.x, 0, idx))), Var(index_select(rows.y, 0, idx)));
      backward(loss);
      opt.step();
      loss_sum += loss.item() * static_cast<double>(idx.size());
    }
    BaselineProgress p{.step = epoch, .steps = o.epochs, .train_loss = loss_sum / static_cast<double>(N), .val_loss = net->loss(held)};
    p.best = p.val_loss < best;
    if (p.best) {
      best = p.val_loss;
      best_state.clear();
      for (const auto& [name, t] : net->state_dict()) best_state[name] = t.clone();
    }
    p.seconds = seconds_since(start);
    if (progress) progress(p);
  }
  if (best_state.empty()) fail("[FcBaseline] the validation loss was never finite: training diverged");
  net->load_state_dict(best_state);
  return FcBaseline(std::move(net), o.alpha);
}

Tensor FcBaseline::first_derivatives(const Sequence& s) const {
  const Tensor features = nonrecurrent_features(s);
  if (features.shape()[1] != net_->channels() * kFeaturesPerChannel)
    fail("[FcBaseline] sequence '{}' has {} channels, the model {}", s.id, s.noisy.shape()[1], net_->channels());
  return first_order_columns(net_->predict(features));
}

Tensor FcBaseline::clean(const Sequence& s) const {
  return blend_first_derivative(s.noisy, first_derivatives(s), frame_deltas(s), alpha_);
}

void FcBaseline::save(const std::string& path) const {
  Checkpoint c;
  c.model = kFcModel;
  c.config = {{"fc.channels", std::to_string(net_->channels())},
              {"fc.hidden", std::to_string(net_->hidden())},
              {"fc.hidden_layers", std::to_string(net_->hidden_layers())},
              {"fc.order", std::to_string(K)},
              {"fc.alpha", fmt::format("{}", alpha_)}};
  c.weights = net_->state_dict();
  save_checkpoint(path, c);
}

FcBaseline FcBaseline::load(const std::string& path) {
  const Checkpoint c = load_checkpoint(path, kFcModel);
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (config_int(c.config, "fc.order", path, 1, kMax) != K)
    fail("{}: the model uses derivatives of order {}, this mograd order {}", path, config_value(c.config, "fc.order", path), K);
  const std::int64_t channels = config_int(c.config, "fc.channels", path, 1, kMax),
                     hidden = config_int(c.config, "fc.hidden", path, 1, kMax),
                     layers = config_int(c.config, "fc.hidden_layers", path, 1, kMax);
  Generator unused_init;  // the weights come from the file
  auto net = build_under_budget(
      c, fmt::format("{}: config declares an FC baseline of {} x {} units over {} channels", path, layers, hidden, channels),
      [&] { return std::make_unique<FcNet>(channels, hidden, layers, unused_init); });
  load_weights(*net, c, path);
  const double inf = std::numeric_limits<double>::infinity();
  return FcBaseline(std::move(net), config_real(c.config, "fc.alpha", path, -inf, inf, "a number"));
}

}  // namespace mograd
