#include "train/models/cleaner_stream.h"

#include <algorithm>
#include <cmath>

#include "layers/lstm_kernels.h"
#include "tensor/error.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

std::vector<float> values_of(const Tensor& t) {
  if (t.dtype() != Dtype::f32) fail("[clean] the streamed cleaner runs float32 models, got {}", dtype_name(t.dtype()));
  return {t.data<float>(), t.data<float>() + t.numel()};
}

}  // namespace

CleanerStream::CleanerStream(Cleaner& model, WeightFormat format) : config_(model.config()) {
  const std::int64_t M = config_.num_channels(), K = config_.order, H = config_.hidden;
  for (std::int64_t l = 0; l < config_.layers; ++l) {
    LSTMCell& cell = model.cell(static_cast<std::size_t>(l));
    const std::int64_t in = cell.input_size();
    std::vector<float> bias = values_of(cell.b_ih().value());
    const std::vector<float> b_hh = values_of(cell.b_hh().value());
    for (std::size_t j = 0; j < bias.size(); ++j) bias[j] += b_hh[j];
    layers_.push_back({.w = PackedMatrix(concat({cell.w_ih().value(), cell.w_hh().value()}, 0), format),
                       .bias = std::move(bias),
                       .xh = std::vector<float>(static_cast<std::size_t>(in + H)),
                       .a = std::vector<float>(static_cast<std::size_t>(4 * H)),
                       .h = std::vector<float>(static_cast<std::size_t>(H)),
                       .c = std::vector<float>(static_cast<std::size_t>(H)),
                       .tanh_c = std::vector<float>(static_cast<std::size_t>(H)),
                       .residual = in == H});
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
  for (const Layer& l : layers_) bytes += l.w.bytes();
  return bytes;
}

void CleanerStream::reset() { frames_ = 0; }

void CleanerStream::first_frame(std::span<const float> frame) {
  std::copy(frame.begin(), frame.end(), estimate_.begin());
  std::fill(estimate_derivs_.begin(), estimate_derivs_.end(), 0.f);
  std::fill(input_levels_.begin(), input_levels_.end(), 0.f);
  std::copy(frame.begin(), frame.end(), input_levels_.begin());
  for (Layer& l : layers_) {
    std::fill(l.h.begin(), l.h.end(), 0.f);
    std::fill(l.c.begin(), l.c.end(), 0.f);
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
  // u^(0) = x_i[n+1], u^(k) = (u^(k−1)[n+1] − u^(k−1)[n]) / Δt (Cleaner::step, in the same order).
  float* u = u_.data();
  std::copy(frame.begin(), frame.end(), u);
  for (std::int64_t k = 1; k <= K; ++k)
    for (std::int64_t c = 0; c < M; ++c) u[k * M + c] = (u[(k - 1) * M + c] - input_levels_[(k - 1) * M + c]) / dt;
  // The features by variant (cleaner.h's table): the loop's part, then x_c or u.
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
    f = std::copy(u, u + (K + 1) * M, f);
  }
  for (std::size_t j = 0; j < features_.size(); ++j) features_[j] = (features_[j] - mean_[j]) * inv_std_[j];
  // The cells, each on [x | h], with the residual where sizes agree.
  const float* x = features_.data();
  std::int64_t x_size = static_cast<std::int64_t>(features_.size());
  for (Layer& l : layers_) {
    const std::int64_t H = static_cast<std::int64_t>(l.h.size());
    std::copy(x, x + x_size, l.xh.begin());
    std::copy(l.h.begin(), l.h.end(), l.xh.begin() + x_size);
    l.w.multiply(l.xh.data(), l.a.data());
    lstm_gate_step(l.a.data(), l.bias.data(), l.c.data(), l.tanh_c.data(), l.h.data(), H);
    if (l.residual) {
      // The layer's output h' + x goes to the next cell; the state keeps h'. `a` is free now.
      for (std::int64_t j = 0; j < H; ++j) l.a[j] = l.h[j] + x[j];
      x = l.a.data();
    } else {
      x = l.h.data();
    }
    x_size = H;
  }
  // The output's residual (cleaner.h): the input's derivatives, the decaying offset, and
  // the learned correction σ ⊙ (W h + b).
  float* d = d_.data();
  float* estimate = estimate_.data();
  const float* previous_input = input_levels_.data();
  out_w_.multiply(x, d);
  const float decay = (1.f - std::exp(dt * static_cast<float>(-1.0 / config_.offset_decay_s))) / dt;
  for (std::int64_t j = 0; j < K * M; ++j) {
    float skip = u[M + j];
    if (j < M) skip = skip - decay * (estimate[j] - previous_input[j]);
    d[j] = skip + (d[j] + out_bias_[j]) * out_scale_[j];
  }
  for (std::int64_t c = 0; c < M; ++c) estimate[c] += dt * d[c];
  std::copy(d, d + K * M, estimate_derivs_.begin());
  std::copy(u, u + K * M, input_levels_.begin());
  ++frames_;
  return estimate_;
}

}  // namespace mograd
