#include "train/models/cleaner.h"

#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "autograd/ops.h"
#include "layers/activations.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"
#include "train/data/windows.h"
#include "train/io/checkpoint_config.h"
#include "train/io/named_choice.h"
#include "train/models/cleaner_stream.h"
#include "train/models/derivatives.h"

namespace mograd {
namespace {

constexpr const char* kVariantNames[] = {"full", "no_loop", "no_corrective", "no_loop_no_corrective"};

// Row n of a time-major [T, B, M] tensor as [B, M] (a view).
Tensor frame_of(const Tensor& x, std::int64_t n) {
  return x.narrow_rows(n, n + 1).reshape({x.shape()[1], x.shape()[2]});
}

}  // namespace

bool has_loop(CleanerVariant v) { return v == CleanerVariant::full || v == CleanerVariant::no_corrective; }
bool has_corrective(CleanerVariant v) { return v == CleanerVariant::full || v == CleanerVariant::no_loop; }

const char* cleaner_variant_name(CleanerVariant v) { return kVariantNames[static_cast<int>(v)]; }

CleanerVariant parse_cleaner_variant(const std::string& name) {
  return choice_from_name<CleanerVariant>(name, kVariantNames, "cleaner", "variant");
}

std::int64_t CleanerConfig::input_features() const {
  const std::int64_t M = num_channels(), K = order;
  const std::int64_t loop = has_loop(variant) ? M * (1 + K) : 0;
  const std::int64_t signal = has_corrective(variant) ? M * K : M * (K + 1);
  return loop + signal;
}

const char* cleaner_output_name(CleanerOutput o) { return o == CleanerOutput::derivative ? "derivative" : "anchored"; }

CleanerOutput parse_cleaner_output(const std::string& name) {
  if (name == "derivative") return CleanerOutput::derivative;
  if (name == "anchored") return CleanerOutput::anchored;
  fail("unknown cleaner output '{}' (expected derivative or anchored)", name);
}

std::string CleanerConfig::form_name() const {
  return std::string(cleaner_variant_name(variant)) + (output == CleanerOutput::anchored ? " + anchored output" : "");
}

void CleanerConfig::write_to(std::map<std::string, std::string>& config) const {
  config["cleaner.channels"] = fmt::format("{}", fmt::join(channels, ","));
  config["cleaner.layers"] = std::to_string(layers);
  config["cleaner.hidden"] = std::to_string(hidden);
  config["cleaner.order"] = std::to_string(order);
  config["cleaner.dropout"] = fmt::format("{}", dropout);
  config["cleaner.variant"] = cleaner_variant_name(variant);
  config["cleaner.offset_decay_s"] = fmt::format("{}", offset_decay_s);
  config["cleaner.output"] = cleaner_output_name(output);
  config["cleaner.first_residual"] = first_cell_residual ? "projection" : "none";
  config["cleaner.cell"] = recurrent_cell_name(cell);
}

CleanerConfig CleanerConfig::read_from(const std::map<std::string, std::string>& config, const std::string& path) {
  CleanerConfig c;
  c.channels = config_names(config, "cleaner.channels", path);
  c.layers = config_int(config, "cleaner.layers", path, 1, 64);
  c.hidden = config_int(config, "cleaner.hidden", path, 1, 1 << 16);
  c.order = config_int(config, "cleaner.order", path, 1, 8);
  c.dropout = config_real(config, "cleaner.dropout", path, 0.0, 1.0, "a probability in [0, 1)");
  c.offset_decay_s = config_real(config, "cleaner.offset_decay_s", path, 1e-6, 1e6, "seconds > 0");
  try {
    // Checkpoints from before the choice existed have the anchored output.
    const auto out = config.find("cleaner.output");
    c.output = out == config.end() ? CleanerOutput::anchored : parse_cleaner_output(out->second);
    c.variant = parse_cleaner_variant(config_value(config, "cleaner.variant", path));
    // Checkpoints from before the first cell had its residual have none.
    const auto first = config.find("cleaner.first_residual");
    c.first_cell_residual = first != config.end() && first->second == "projection";
    if (first != config.end() && first->second != "projection" && first->second != "none")
      fail("cleaner.first_residual is '{}', expected projection or none", first->second);
    // Checkpoints from before the choice existed have LSTM cells.
    const auto cell = config.find("cleaner.cell");
    c.cell = cell == config.end() ? RecurrentCellKind::lstm : parse_recurrent_cell(cell->second);
  } catch (const Error& e) {
    fail("{}: {}", path, e.what());
  }
  return c;
}

Cleaner::Cleaner(CleanerConfig config, Generator& gen) : config_(std::move(config)), dropout_gen_(&gen) {
  if (config_.channels.empty()) fail("[cleaner] no channels");
  if (!(config_.offset_decay_s > 0)) fail("[cleaner] offset_decay_s must be positive, got {}", config_.offset_decay_s);
  if (config_.layers < 1 || config_.hidden < 1 || config_.order < 1)
    fail("[cleaner] layers, hidden and order must be positive, got {}, {}, {}", config_.layers, config_.hidden,
         config_.order);
  const std::int64_t F = config_.input_features(), M = config_.num_channels();
  for (std::int64_t l = 0; l < config_.layers; ++l) {
    const std::int64_t in = l == 0 ? F : config_.hidden;
    std::shared_ptr<RecurrentCell> cell;
    if (config_.cell == RecurrentCellKind::gru)
      cell = std::make_shared<GRUCell>(in, config_.hidden, gen);
    else
      cell = std::make_shared<LSTMCell>(in, config_.hidden, gen);
    cells_.push_back(register_module(std::to_string(l), cell));
  }
  if (config_.projects_first_residual())
    input_projection_ = register_module("in_proj", std::make_shared<Linear>(F, config_.hidden, gen, LinearOptions{.bias = false}));
  output_ = register_module("out", std::make_shared<Linear>(config_.hidden, config_.order * M, gen));
  // A zero dense layer to start from: the anchored output is then its residual alone (the
  // input); the derivative output holds its first frame until start_from_the_input.
  for (Tensor t : {output_->weight().value(), output_->bias()->value()}) fill_(t, 0.0);  // shares the storage
  feature_mean_ = &register_buffer("feature_mean", Tensor::zeros({F}));
  feature_inv_std_ = &register_buffer("feature_inv_std", Tensor::ones({F}));
  output_scale_ = &register_buffer("output_scale", Tensor::ones({config_.order * M}));
}

void Cleaner::set_cell_impl(RecurrentImpl impl) {
  for (auto& cell : cells_) cell->set_impl(impl);
}

std::string Cleaner::describe() const {
  return fmt::format("Cleaner({} channels, {} x {}({}), K {}, dropout {}, {}, {} output)", config_.num_channels(),
                     config_.layers, config_.cell == RecurrentCellKind::gru ? "GRU" : "LSTM", config_.hidden, config_.order, config_.dropout,
                     cleaner_variant_name(config_.variant), cleaner_output_name(config_.output));
}

std::vector<Var> Cleaner::signal(const CleanerState& state, const std::vector<Var>& u, const Var& dt) const {
  if (!has_corrective(config_.variant)) return u;
  std::vector<Var> corrective;
  for (std::int64_t k = 1; k <= config_.order; ++k) {
    const Var& e = k == 1 ? state.estimate : state.estimate_derivs[k - 2];
    corrective.push_back((u[k - 1] - e) / dt);
  }
  return corrective;
}

std::int64_t Cleaner::identity_feature(std::int64_t j) const {
  const std::int64_t K = config_.order, M = config_.num_channels();
  const std::int64_t loop = has_loop(config_.variant) ? M * (1 + K) : 0;  // x̂, x̂^(1..K) first
  return loop + (has_corrective(config_.variant) ? 0 : M) + j;             // x_c^(1..K), or u^(1..K) after u^(0)
}

Var Cleaner::features(const CleanerState& state, const std::vector<Var>& signal) const {
  std::vector<Var> parts;
  if (has_loop(config_.variant)) {
    parts.push_back(state.estimate);
    for (const Var& d : state.estimate_derivs) parts.push_back(d);
  }
  parts.insert(parts.end(), signal.begin(), signal.end());
  return (concat(parts, 1) - Var(*feature_mean_)) * Var(*feature_inv_std_);
}

CleanerState Cleaner::initial_state(const Var& first) const {
  CleanerState s;
  s.estimate = first;
  const Tensor zero = Tensor::zeros(first.value().shape());
  s.estimate_derivs.assign(config_.order, Var(zero));
  s.input_levels.assign(config_.order, Var(zero));
  s.input_levels[0] = first;
  s.cells.resize(config_.layers);
  return s;
}

CleanerCellState Cleaner::advance_cell(std::size_t layer, const Var& x, const CleanerCellState& state) {
  if (config_.cell == RecurrentCellKind::gru)
    return {static_cast<GRUCell&>(*cells_[layer]).forward(x, {state.h}).h, Var()};
  const LSTMState next = static_cast<LSTMCell&>(*cells_[layer]).forward(x, {state.h, state.c});
  return {next.h, next.c};
}

Var Cleaner::step(CleanerState& state, const Var& next_input, const Var& dt) {
  const std::int64_t K = config_.order, M = config_.num_channels();
  std::vector<Var> u{next_input};
  for (std::int64_t k = 1; k <= K; ++k) u.push_back((u[k - 1] - state.input_levels[k - 1]) / dt);
  const std::vector<Var> sig = signal(state, u, dt);
  Var x = features(state, sig);
  for (std::size_t l = 0; l < cells_.size(); ++l) {
    state.cells[l] = advance_cell(l, x, state.cells[l]);
    // Dropout on the cell's branch, not on the residual (x + dropout(cell(x)), as residual
    // networks place it): dropping the residual would cut the linear path from x_c to the
    // output at random, a loop gain of 0 or 1/(1 − p) from frame to frame.
    Var h = state.cells[l].h;
    if (config_.dropout > 0 && is_training()) h = dropout(h, config_.dropout, true, *dropout_gen_);
    if (l == 0 && input_projection_)
      h = h + input_projection_->forward(x);
    else if (x.value().shape() == h.value().shape())
      h = h + x;
    x = h;
  }
  // The output's residual (see the header): the input's own derivatives, the offset from
  // the input decaying with time constant τ, and the learned correction.
  Var d = output_->forward(x) * Var(*output_scale_);
  if (config_.output == CleanerOutput::anchored) {
    std::vector<Var> skip(u.begin() + 1, u.end());
    const Var decay = (1.0 - exp(dt * (-1.0 / config_.offset_decay_s))) / dt;
    skip[0] = skip[0] - decay * (state.estimate - state.input_levels[0]);
    d = concat(skip, 1) + d;
  }
  state.estimate = state.estimate + dt * slice(d, 1, 0, M);
  for (std::int64_t k = 0; k < K; ++k) state.estimate_derivs[k] = slice(d, 1, k * M, (k + 1) * M);
  state.input_levels.assign(u.begin(), u.begin() + K);
  return d;
}

Cleaner::Output Cleaner::forward(const Tensor& noisy, const Tensor& dt) {
  if (noisy.rank() != 3 || noisy.shape()[2] != config_.num_channels())
    fail("[cleaner] expected noisy [T, B, {}], got {}", config_.num_channels(), noisy.shape().str());
  const std::int64_t T = noisy.shape()[0], B = noisy.shape()[1], M = noisy.shape()[2];
  if (!(dt.shape() == Shape({T, B, 1}))) fail("[cleaner] expected dt [{}, {}, 1], got {}", T, B, dt.shape().str());
  if (T < 2) fail("[cleaner] a window needs at least 2 frames, got {}", T);
  CleanerState state = initial_state(Var(frame_of(noisy, 0)));
  std::vector<Var> estimates{reshape(state.estimate, {1, B, M})}, derivs;
  for (std::int64_t n = 0; n + 1 < T; ++n) {
    const Var d = step(state, Var(frame_of(noisy, n + 1)), Var(frame_of(dt, n)));
    estimates.push_back(reshape(state.estimate, {1, B, M}));
    derivs.push_back(reshape(d, {1, B, config_.order * M}));
  }
  return {concat(estimates, 0), concat(derivs, 0)};
}

Tensor Cleaner::clean(const Tensor& noisy, const Tensor& dt, WeightFormat format, int slices) {
  const std::int64_t M = config_.num_channels();
  if (noisy.rank() != 2 || noisy.shape()[1] != M || noisy.dtype() != Dtype::f32)
    fail("[cleaner] expected a float32 [T, {}] sequence, got {} {}", M, dtype_name(noisy.dtype()), noisy.shape().str());
  const std::int64_t T = noisy.shape()[0];
  if (!(dt.shape() == Shape({T}))) fail("[cleaner] expected one time step per frame, [{}], got {}", T, dt.shape().str());
  Tensor out = Tensor::empty({T, M});
  const Tensor dt64 = dt.to(Dtype::f64);
  CleanerStream stream(*this, format, slices);
  const float* x = noisy.data<float>();
  float* y = out.data<float>();
  for (std::int64_t n = 0; n < T; ++n) {
    // Δt[n − 1] is the step from frame n − 1 to frame n (the first frame's is not used).
    const std::span<const float> cleaned = stream.step({x + n * M, static_cast<std::size_t>(M)}, n > 0 ? dt64.data<double>()[n - 1] : 1.0);
    std::copy(cleaned.begin(), cleaned.end(), y + n * M);
  }
  return out;
}

void Cleaner::fit_normalisation(const std::vector<Sequence>& sequences) {
  NoGradGuard no_grad;
  const std::int64_t K = config_.order, M = config_.num_channels(), F = config_.input_features();
  std::vector<double> f_sum(F, 0.0), f_sq(F, 0.0), d_sq(K * M, 0.0);
  double rows = 0.0;
  // features() standardises with the current statistics: measure the raw features.
  fill_(*feature_mean_, 0.0);
  fill_(*feature_inv_std_, 1.0);
  // A chunk of rows at a time, with K + 1 frames of context either side: the memory follows
  // the chunk, not the sequence (a 10^6-frame take needed 2.6 GB at once). Each row's
  // features depend only on its neighbours within that context, and the rows are summed in
  // the same order, so the statistics are those of the whole sequence at once.
  constexpr std::int64_t kChunkRows = std::int64_t{1} << 14;
  for (const Sequence& s : sequences) {
    const std::int64_t T = s.frames();
    if (T < K + 2 || !s.noisy.defined()) continue;
    if (s.clean.shape()[1] != M) fail("[cleaner] sequence {} has {} channels, the model {}", s.id, s.clean.shape()[1], M);
    const Tensor dt_all = frame_deltas(s).to(Dtype::f32).reshape({T, 1});
    for (std::int64_t a = 0; a < T - 1; a += kChunkRows) {
      const std::int64_t b = std::min(T - 1, a + kChunkRows);
      const std::int64_t a0 = std::max<std::int64_t>(0, a - (K + 1)), b0 = std::min(T, b + K + 1), n = b0 - a0;
      const Tensor dt = slice(dt_all, 0, a0, b0);
      // x^(0..K)[n] of a track, forward differences, 0 past the end.
      auto forward_derivatives = [&](const Tensor& track) {
        std::vector<Tensor> d{slice(track, 0, a0, b0)};
        for (std::int64_t k = 1; k <= K; ++k) d.push_back(pad(forward_difference(d.back(), dt), 0, 0, 1));
        return d;
      };
      const std::vector<Tensor> clean_d = forward_derivatives(s.clean);
      // Every frame of the chunk at once, time as the batch, a track standing in for the
      // estimate: for the anchored output the clean one (what the estimate should be); for the
      // derivative output the noisy one, what the estimate is when training starts from the
      // input (start_from_the_input): measured on the clean track, the noisy derivatives the
      // loop feeds back would stand hundreds of deviations out, and a step of the optimizer
      // on their weights would be a loop gain past 1.
      const std::vector<Tensor> stand_in_d =
          config_.output == CleanerOutput::derivative ? forward_derivatives(s.noisy) : clean_d;
      std::vector<Tensor> noisy_u{slice(s.noisy, 0, a0, b0)};
      for (std::int64_t k = 1; k <= K; ++k) noisy_u.push_back(backward_difference(noisy_u.back(), dt));
      CleanerState st;
      st.estimate = Var(slice(stand_in_d[0], 0, 0, n - 1));
      for (std::int64_t k = 1; k <= K; ++k) st.estimate_derivs.push_back(Var(pad(slice(stand_in_d[k], 0, 0, n - 2), 0, 1, 0)));
      std::vector<Var> u;
      for (std::int64_t k = 0; k <= K; ++k) u.push_back(Var(slice(noisy_u[k], 0, 1, n)));
      const Tensor raw = features(st, signal(st, u, Var(slice(dt, 0, 0, n - 1)))).value();
      const float* f = raw.data<float>();
      for (std::int64_t r = a - a0; r < b - a0; ++r)
        for (std::int64_t j = 0; j < F; ++j) {
          f_sum[j] += f[r * F + j];
          f_sq[j] += static_cast<double>(f[r * F + j]) * f[r * F + j];
        }
      for (std::int64_t k = 1; k <= K; ++k) {
        const float* d = clean_d[k].data<float>();
        for (std::int64_t r = a - a0; r < std::min(b, T - k) - a0; ++r)
          for (std::int64_t c = 0; c < M; ++c) d_sq[(k - 1) * M + c] += static_cast<double>(d[r * M + c]) * d[r * M + c];
      }
    }
    rows += static_cast<double>(T - 1);
  }
  if (rows < 2) fail("[cleaner] no training sequence with a noisy track and at least {} frames", K + 2);
  float* mean = feature_mean_->data<float>();
  float* inv = feature_inv_std_->data<float>();
  for (std::int64_t j = 0; j < F; ++j) {
    const double m = f_sum[j] / rows, var = std::max(0.0, f_sq[j] / rows - m * m);
    mean[j] = static_cast<float>(m);
    inv[j] = static_cast<float>(1.0 / std::max(std::sqrt(var), 1e-4));
  }
  float* scale = output_scale_->data<float>();
  for (std::int64_t j = 0; j < K * M; ++j) scale[j] = static_cast<float>(std::max(std::sqrt(d_sq[j] / rows), 1e-3));
  // The derivative output starts as its identity signal: scaled by that signal's std, the
  // dense layer's start is a weight of 1 (scaled by the clean derivatives', up to several
  // hundred where a channel barely moves, too large for the optimizer's steps to lower).
  if (config_.output == CleanerOutput::derivative)
    for (std::int64_t j = 0; j < K * M; ++j) scale[j] = 1.f / inv[identity_feature(j)];
}

void Cleaner::start_from_the_input() {
  if (config_.output != CleanerOutput::derivative) return;
  NoGradGuard no_grad;
  const std::int64_t K = config_.order, M = config_.num_channels(), H = config_.hidden, F = config_.input_features();
  // The unit that carries feature f into the last cell's output: the projection's choice,
  // or f itself when the first cell's input is as wide as its output.
  const bool same_width = F == H;
  if (!input_projection_ && !same_width) return;  // no linear path (a checkpoint from before)
  Tensor w = output_->weight().value(), b = output_->bias()->value();  // share the storage
  fill_(w, 0.0);
  fill_(b, 0.0);
  Tensor p;
  if (input_projection_) {
    p = input_projection_->weight().value();
    fill_(p, 0.0);
  }
  const float* mean = feature_mean_->data<float>();
  const float* inv_std = feature_inv_std_->data<float>();
  const float* scale = output_scale_->data<float>();
  // Output j reads the unit that carries standardised feature f: σ_j (f_std / (σ_j ι_f) + μ_f / σ_j)
  // is the feature itself. Outputs past H (more outputs than units) start from zero.
  for (std::int64_t j = 0; j < std::min(K * M, H); ++j) {
    const std::int64_t f = identity_feature(j), unit = p.defined() ? j : f;
    if (p.defined()) p.data<float>()[f * H + j] = 1.f;
    w.data<float>()[unit * K * M + j] = 1.f / (scale[j] * inv_std[f]);
    b.data<float>()[j] = mean[f] / scale[j];
  }
}

}  // namespace mograd
