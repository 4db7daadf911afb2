#include "train/models/cleaner_stream.h"

#include <algorithm>
#include <cmath>

#include <omp.h>

#include "layers/gru_kernels.h"
#include "layers/lstm_kernels.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

std::vector<float> values_of(const Tensor& t) {
  if (t.dtype() != Dtype::f32) fail("[clean] the streamed cleaner runs float32 models, got {}", dtype_name(t.dtype()));
  return {t.data<float>(), t.data<float>() + t.numel()};
}

// Units [0, H) cut into `n` slices of whole SIMD packets (16 floats) where possible.
std::vector<std::pair<std::int64_t, std::int64_t>> unit_ranges(std::int64_t H, std::size_t n) {
  const std::int64_t packets = (H + 15) / 16, per = packets / static_cast<std::int64_t>(n),
                     extra = packets % static_cast<std::int64_t>(n);
  std::vector<std::pair<std::int64_t, std::int64_t>> ranges;
  for (std::int64_t s = 0, u = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::int64_t end = std::min(H, u + 16 * (per + (s < extra ? 1 : 0)));
    ranges.emplace_back(u, end);
    u = end;
  }
  return ranges;
}

// Columns j of gate g for units [u0, u1) of a [rows, G·H] matrix, gate-major ([i f g o] of
// an LSTM, [r z n] of a GRU).
Tensor gate_columns(const Tensor& w, std::int64_t gates, std::int64_t H, std::int64_t u0, std::int64_t u1) {
  std::vector<Tensor> parts;
  for (std::int64_t g = 0; g < gates; ++g) parts.push_back(slice(w, w.rank() - 1, g * H + u0, g * H + u1));
  return concat(parts, w.rank() - 1);
}

}  // namespace

CleanerStream::CleanerStream(Cleaner& model, WeightFormat format, int slices) : config_(model.config()) {
  const std::int64_t M = config_.num_channels(), K = config_.order, H = config_.hidden;
  if (slices < 1) fail("[clean] a frame needs at least one slice, got {}", slices);
  slices_ = static_cast<std::size_t>(std::min<std::int64_t>(slices, (H + 15) / 16));
  for (std::int64_t l = 0; l < config_.layers; ++l) {
    RecurrentCell& cell = model.cell(static_cast<std::size_t>(l));
    const std::int64_t in = cell.input_size();
    const bool gru = config_.cell == RecurrentCellKind::gru;
    const std::int64_t G = gru ? 3 : 4;
    // An LSTM's products are one: [x | h]·[W_ih; W_hh] and both biases at once.
    const Tensor w = gru ? cell.w_ih().value() : concat({cell.w_ih().value(), cell.w_hh().value()}, 0);
    const Tensor bias = gru ? cell.b_ih().value() : add(cell.b_ih().value(), cell.b_hh().value());
    Linear* projection = l == 0 ? model.first_residual_projection() : nullptr;
    Layer layer;
    layer.in = in;
    layer.projected = projection != nullptr;
    layer.residual = !layer.projected && in == H;
    for (const auto& [u0, u1] : unit_ranges(H, slices_)) {
      const std::size_t n = static_cast<std::size_t>(u1 - u0);
      layer.slices.push_back(
          {.u0 = u0,
           .u1 = u1,
           .w = PackedMatrix(gate_columns(w, G, H, u0, u1), format),
           .w_hh = gru ? PackedMatrix(gate_columns(cell.w_hh().value(), G, H, u0, u1), format) : PackedMatrix(),
           .projection = projection ? PackedMatrix(slice(projection->weight().value(), 1, u0, u1), format) : PackedMatrix(),
           .bias = values_of(gate_columns(bias, G, H, u0, u1)),
           .bias_hh = gru ? values_of(gate_columns(cell.b_hh().value(), G, H, u0, u1)) : std::vector<float>(),
           .xh = std::vector<float>(gru ? 0 : static_cast<std::size_t>(in + H)),
           .a = std::vector<float>(static_cast<std::size_t>(G) * n),
           .gh = std::vector<float>(gru ? 3 * n : 0),
           .tanh_c = std::vector<float>(gru ? 0 : n),
           .projected = std::vector<float>(projection ? n : 0)});
    }
    for (auto& h : layer.h) h.assign(static_cast<std::size_t>(H), 0.f);
    layer.c.assign(static_cast<std::size_t>(H), 0.f);
    layer.out.assign(static_cast<std::size_t>(H), 0.f);
    layers_.push_back(std::move(layer));
  }
  Linear& out = model.output_layer();
  out_w_ = PackedMatrix(out.weight().value(), format);
  out_bias_ = out.bias() ? values_of(out.bias()->value()) : std::vector<float>(static_cast<std::size_t>(K * M), 0.f);
  out_scale_ = values_of(model.output_scale());
  mean_ = values_of(model.feature_mean());
  inv_std_ = values_of(model.feature_inv_std());
  estimate_.resize(static_cast<std::size_t>(M));
  estimate_derivs_.resize(static_cast<std::size_t>(K * M));
  input_levels_.resize(static_cast<std::size_t>(K * M));
  u_.resize(static_cast<std::size_t>((K + 1) * M));
  features_.resize(static_cast<std::size_t>(config_.input_features()));
  d_.resize(static_cast<std::size_t>(K * M));
}

std::int64_t CleanerStream::weight_bytes() const {
  std::int64_t bytes = out_w_.bytes();
  for (const Layer& l : layers_)
    for (const Slice& s : l.slices)
      bytes += s.w.bytes() + (config_.cell == RecurrentCellKind::gru ? s.w_hh.bytes() : 0) +
               (l.projected ? s.projection.bytes() : 0);
  return bytes;
}

void CleanerStream::reset() { frames_ = 0; }

void CleanerStream::first_frame(std::span<const float> frame) {
  std::copy(frame.begin(), frame.end(), estimate_.begin());
  std::fill(estimate_derivs_.begin(), estimate_derivs_.end(), 0.f);
  std::fill(input_levels_.begin(), input_levels_.end(), 0.f);
  std::copy(frame.begin(), frame.end(), input_levels_.begin());
  for (Layer& l : layers_) {
    for (auto& h : l.h) std::fill(h.begin(), h.end(), 0.f);
    std::fill(l.c.begin(), l.c.end(), 0.f);
  }
}

// u^(0) = x_i[n+1], u^(k) = (u^(k−1)[n+1] − u^(k−1)[n]) / Δt, and the standardised features
// by variant (cleaner.h's table): the loop's part, then x_c or u — Cleaner::step's order.
void CleanerStream::features(std::span<const float> frame, float dt) {
  const std::int64_t M = config_.num_channels(), K = config_.order;
  float* u = u_.data();
  std::copy(frame.begin(), frame.end(), u);
  for (std::int64_t k = 1; k <= K; ++k)
    for (std::int64_t c = 0; c < M; ++c) u[k * M + c] = (u[(k - 1) * M + c] - input_levels_[(k - 1) * M + c]) / dt;
  float* f = features_.data();
  if (has_loop(config_.variant)) {
    f = std::copy(estimate_.begin(), estimate_.end(), f);
    f = std::copy(estimate_derivs_.begin(), estimate_derivs_.end(), f);
  }
  if (has_corrective(config_.variant)) {
    for (std::int64_t k = 1; k <= K; ++k) {
      const float* e = k == 1 ? estimate_.data() : estimate_derivs_.data() + (k - 2) * M;
      for (std::int64_t c = 0; c < M; ++c) *f++ = (u[(k - 1) * M + c] - e[c]) / dt;
    }
  } else {
    std::copy(u, u + (K + 1) * M, f);
  }
  for (std::size_t j = 0; j < features_.size(); ++j) features_[j] = (features_[j] - mean_[j]) * inv_std_[j];
}

const float* CleanerStream::network_output(int parity) const {
  const Layer& last = layers_.back();
  return last.residual || last.projected ? last.out.data() : last.h[parity].data();
}

void CleanerStream::lstm_slice(Layer& l, Slice& sl, const float* x, const float* h_old, float* h_new) {
  std::copy(x, x + l.in, sl.xh.begin());
  std::copy(h_old, h_old + l.h[0].size(), sl.xh.begin() + l.in);
  sl.w.multiply(sl.xh.data(), sl.a.data());
  lstm_gate_step(sl.a.data(), sl.bias.data(), l.c.data() + sl.u0, sl.tanh_c.data(), h_new, sl.u1 - sl.u0);
}

void CleanerStream::gru_slice(Slice& sl, const float* x, const float* h_old, float* h_new) {
  sl.w.multiply(x, sl.a.data());  // gi = x·W_ih + b_ih
  for (std::size_t j = 0; j < sl.a.size(); ++j) sl.a[j] += sl.bias[j];
  sl.w_hh.multiply(h_old, sl.gh.data());
  gru_gate_step(sl.a.data(), sl.gh.data(), sl.bias_hh.data(), h_old + sl.u0, h_new, sl.u1 - sl.u0);
}

void CleanerStream::run_slice(std::size_t s, int parity) {
  const float* x = features_.data();
  for (Layer& l : layers_) {
    Slice& sl = l.slices[s];
    const float* h_old = l.h[1 - parity].data();
    float* h = l.h[parity].data() + sl.u0;
    if (config_.cell == RecurrentCellKind::gru)
      gru_slice(sl, x, h_old, h);
    else
      lstm_slice(l, sl, x, h_old, h);
    // The layer's output h' + x (or h' + P x) goes to the next cell; the state keeps h'.
    if (l.residual)
      for (std::int64_t j = sl.u0; j < sl.u1; ++j) l.out[j] = l.h[parity][j] + x[j];
    if (l.projected) {
      sl.projection.multiply(x, sl.projected.data());
      for (std::int64_t j = sl.u0; j < sl.u1; ++j) l.out[j] = l.h[parity][j] + sl.projected[j - sl.u0];
    }
    if (slices_ > 1) {
#pragma omp barrier
    }
    x = l.residual || l.projected ? l.out.data() : l.h[parity].data();
  }
}

std::span<const float> CleanerStream::step(std::span<const float> frame, double dt_seconds) {
  const std::int64_t M = config_.num_channels(), K = config_.order;
  if (static_cast<std::int64_t>(frame.size()) != M)
    fail("[clean] a frame has {} values, the model {} channels", frame.size(), M);
  if (frames_ == 0) {
    first_frame(frame);
    ++frames_;
    return estimate_;
  }
  if (!(std::isfinite(dt_seconds) && dt_seconds > 0))
    fail("[clean] frame {}: the time step is {} s; expected time stamps that increase", frames_, dt_seconds);
  const float dt = static_cast<float>(dt_seconds);
  features(frame, dt);
  const int parity = static_cast<int>(frames_ & 1);
  if (slices_ == 1) {
    run_slice(0, parity);
  } else {
#pragma omp parallel num_threads(static_cast<int>(slices_))
    run_slice(static_cast<std::size_t>(omp_get_thread_num()), parity);
  }
  // The output's residual (cleaner.h): the input's derivatives, the decaying offset, and
  // the learned correction σ ⊙ (W h + b).
  const float* u = u_.data();
  float* d = d_.data();
  float* estimate = estimate_.data();
  const float* previous_input = input_levels_.data();
  out_w_.multiply(network_output(parity), d);
  const bool anchored = config_.output == CleanerOutput::anchored;
  const float decay = (1.f - std::exp(dt * static_cast<float>(-1.0 / config_.offset_decay_s))) / dt;
  for (std::int64_t j = 0; j < K * M; ++j) {
    float skip = anchored ? u[M + j] : 0.f;
    if (anchored && j < M) skip = skip - decay * (estimate[j] - previous_input[j]);
    d[j] = skip + (d[j] + out_bias_[j]) * out_scale_[j];
  }
  for (std::int64_t c = 0; c < M; ++c) estimate[c] += dt * d[c];
  std::copy(d, d + K * M, estimate_derivs_.begin());
  std::copy(u, u + K * M, input_levels_.begin());
  ++frames_;
  return estimate_;
}

}  // namespace mograd
