// BatchNorm1D. Training mode is one recorded node ("batch_norm"): its forward is two
// passes over x (mean and variance together, then the output) and, when the backward runs without building a
// graph (create_graph off: every first-order training step), its backward is two more
// (two per-channel sums, then dx). When the backward itself is recorded (create_graph on,
// for a gradient of a gradient), the same formulas are written in differentiable Var ops,
// so batch normalisation is differentiable to any order:
//   x̂ = (x − μ)·rstd,  rstd = 1/√(σ² + eps),  y = x̂·w + b,  ĝ = g·w
//   dx = rstd·(ĝ − mean(ĝ) − x̂·mean(ĝ·x̂)),  dw = Σ g·x̂,  db = Σ g   (means and sums over B·T)
// Eval mode is a composite (y = x·scale + shift with [C] vectors folded first).
#include "layers/batch_norm.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>

#include "autograd/ops.h"
#include "autograd/record.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

// Rows of x [N, C] are cut into blocks of this many for the per-channel sums: each block's
// partial sums are computed (in parallel) and then added in block order, so the result does
// not depend on the thread count.
constexpr std::int64_t kRowBlock = 128;

// Every axis but the last (the channels).
std::vector<int> statistic_axes(int rank) {
  std::vector<int> axes(static_cast<std::size_t>(rank - 1));
  std::iota(axes.begin(), axes.end(), 0);
  return axes;
}

std::int64_t values_per_channel(const Shape& s) { return s.numel() / std::max<std::int64_t>(s[s.rank() - 1], 1); }

// `width` per-channel sums over the N rows (for C channels, width is a multiple of C), in
// double, deterministically: `f(r0, r1, acc)` adds rows [r0, r1) into acc[0..width).
template <class F> std::vector<double> channel_sums(std::int64_t N, std::int64_t width, F&& f) {
  const std::int64_t blocks = (N + kRowBlock - 1) / kRowBlock;
  std::vector<double> partial(static_cast<std::size_t>(blocks * width), 0.0);
  const std::int64_t grain = std::max<std::int64_t>(1, kParallelGrain / std::max<std::int64_t>(kRowBlock * width, 1));
  parallel_for(blocks, grain, [&](std::int64_t b0, std::int64_t b1) {
    for (std::int64_t b = b0; b < b1; ++b) f(b * kRowBlock, std::min(N, (b + 1) * kRowBlock), partial.data() + b * width);
  });
  std::vector<double> total(static_cast<std::size_t>(width), 0.0);
  for (std::int64_t b = 0; b < blocks; ++b)
    for (std::int64_t i = 0; i < width; ++i) total[i] += partial[b * width + i];
  return total;
}

// out[r, c] = a[c]·p[r, c] + b[c]·q[r, c] + k[c] (q may be null), rows in parallel.
template <class T>
void channel_affine(T* out, const T* p, const T* q, const std::vector<T>& a, const std::vector<T>& b, const std::vector<T>& k,
                    std::int64_t N, std::int64_t C) {
  const std::int64_t grain = std::max<std::int64_t>(1, kParallelGrain / std::max<std::int64_t>(C, 1));
  parallel_for(N, grain, [&](std::int64_t r0, std::int64_t r1) {
    const T *pa = a.data(), *pb = b.data(), *pk = k.data();
    for (std::int64_t r = r0; r < r1; ++r) {
      const T* pr = p + r * C;
      T* o = out + r * C;
      if (q) {
        const T* qr = q + r * C;
        for (std::int64_t c = 0; c < C; ++c) o[c] = pa[c] * pr[c] + pb[c] * qr[c] + pk[c];
      } else {
        for (std::int64_t c = 0; c < C; ++c) o[c] = pa[c] * pr[c] + pk[c];
      }
    }
  });
}

template <class T> std::vector<T> values_of(const Tensor& t, std::int64_t C, double fill) {
  if (!t.defined()) return std::vector<T>(static_cast<std::size_t>(C), static_cast<T>(fill));
  const T* p = t.data<T>();
  return std::vector<T>(p, p + C);
}

struct BatchStats {
  Tensor mean, var;  // [C], biased variance
};

// Training forward: the batch statistics and y = (x − μ)·rstd·w + b.
Tensor batch_norm_forward(const Tensor& x, const Tensor& w, const Tensor& b, double eps, BatchStats& stats) {
  const std::int64_t C = x.shape()[x.rank() - 1], N = values_per_channel(x.shape());
  Tensor y = Tensor::empty(x.shape(), x.dtype());
  stats.mean = Tensor::empty({C}, x.dtype());
  stats.var = Tensor::empty({C}, x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* xs = x.data<T>();
    // Mean and variance in one pass: Σ d and Σ d² of d = x − x[0] per channel. Shifting by
    // a value of the channel keeps Σd²/N − (Σd/N)² from cancelling when |mean| ≫ std.
    std::vector<double> sums = channel_sums(N, 2 * C, [&](std::int64_t r0, std::int64_t r1, double* acc) {
      for (std::int64_t r = r0; r < r1; ++r)
        for (std::int64_t c = 0; c < C; ++c) {
          const double d = static_cast<double>(xs[r * C + c]) - static_cast<double>(xs[c]);
          acc[c] += d;
          acc[C + c] += d * d;
        }
    });
    std::vector<double> mean(static_cast<std::size_t>(C)), var(static_cast<std::size_t>(C));
    const double n = static_cast<double>(N);
    for (std::int64_t c = 0; c < C; ++c) {
      const double m1 = sums[c] / n;
      mean[c] = static_cast<double>(xs[c]) + m1;
      var[c] = std::max(0.0, sums[C + c] / n - m1 * m1);
    }
    std::vector<T> wv = values_of<T>(w, C, 1.0), bv = values_of<T>(b, C, 0.0), scale(C), shift(C), none;
    T* pm = stats.mean.data<T>();
    T* pv = stats.var.data<T>();
    for (std::int64_t c = 0; c < C; ++c) {
      pm[c] = static_cast<T>(mean[c]);
      pv[c] = static_cast<T>(var[c]);
      double s = static_cast<double>(wv[c]) / std::sqrt(var[c] + eps);
      scale[c] = static_cast<T>(s);
      shift[c] = static_cast<T>(static_cast<double>(bv[c]) - mean[c] * s);
    }
    channel_affine<T>(y.data<T>(), xs, nullptr, scale, none, shift, N, C);
  });
  return y;
}

struct BatchNormGrads {
  Tensor dx, dw, db;
};

// First-order backward on tensors (see the header comment of this file).
BatchNormGrads batch_norm_backward(const Tensor& g, const Tensor& x, const Tensor& w, const BatchStats& stats, double eps,
                                   bool want_dx, bool want_dw, bool want_db) {
  const std::int64_t C = x.shape()[x.rank() - 1], N = values_per_channel(x.shape());
  BatchNormGrads out;
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T *xs = x.data<T>(), *gs = g.data<T>(), *pm = stats.mean.data<T>(), *pv = stats.var.data<T>();
    // S1 = Σ g, S2 = Σ g·(x − μ), in one pass.
    const std::vector<double> sums = channel_sums(N, 2 * C, [&](std::int64_t r0, std::int64_t r1, double* acc) {
      for (std::int64_t r = r0; r < r1; ++r)
        for (std::int64_t c = 0; c < C; ++c) {
          const double gv = static_cast<double>(gs[r * C + c]);
          acc[c] += gv;
          acc[C + c] += gv * (static_cast<double>(xs[r * C + c]) - static_cast<double>(pm[c]));
        }
    });
    const std::vector<double> s1(sums.begin(), sums.begin() + C), s2(sums.begin() + C, sums.end());
    std::vector<T> wv = values_of<T>(w, C, 1.0);
    std::vector<double> rstd(static_cast<std::size_t>(C));
    for (std::int64_t c = 0; c < C; ++c) rstd[c] = 1.0 / std::sqrt(static_cast<double>(pv[c]) + eps);
    if (want_db) out.db = Tensor::from(std::span<const double>(s1), {C}, x.dtype());
    if (want_dw) {
      std::vector<double> dw(static_cast<std::size_t>(C));
      for (std::int64_t c = 0; c < C; ++c) dw[c] = s2[c] * rstd[c];  // Σ g·x̂
      out.dw = Tensor::from(std::span<const double>(dw), {C}, x.dtype());
    }
    if (want_dx) {
      // dx = a·g + b·x + k with a = w·rstd, b = −a·rstd²·S2/N, k = −a·S1/N − b·μ.
      std::vector<T> a(C), bcoef(C), k(C);
      const double n = static_cast<double>(N);
      for (std::int64_t c = 0; c < C; ++c) {
        double av = static_cast<double>(wv[c]) * rstd[c];
        double bv = -av * rstd[c] * rstd[c] * s2[c] / n;
        a[c] = static_cast<T>(av);
        bcoef[c] = static_cast<T>(bv);
        k[c] = static_cast<T>(-av * s1[c] / n - bv * static_cast<double>(pm[c]));
      }
      out.dx = Tensor::empty(x.shape(), x.dtype());
      channel_affine<T>(out.dx.data<T>(), gs, xs, a, bcoef, k, N, C);
    }
  });
  return out;
}

// The same gradients in differentiable Var ops, for a recorded backward.
std::vector<Var> batch_norm_backward_composite(const GradContext& ctx, bool has_w, bool has_b, double eps) {
  const Var& x = ctx.inputs[0];
  const Var& g = ctx.grad;
  const std::vector<int> axes = statistic_axes(x.rank());
  Var mu = mean(x, axes);
  Var centred = x - mu;
  Var rstd = 1.0 / sqrt(mean(square(centred), axes) + eps);
  Var xhat = centred * rstd;
  std::vector<Var> out(ctx.inputs.size());
  if (ctx.needs_grad(0)) {
    Var gh = has_w ? g * ctx.inputs[1] : g;
    out[0] = rstd * (gh - mean(gh, axes) - xhat * mean(gh * xhat, axes));
  }
  if (has_w && ctx.needs_grad(1)) out[1] = sum(g * xhat, axes);
  if (has_b && ctx.needs_grad(has_w ? 2 : 1)) out[has_w ? 2 : 1] = sum(g, axes);
  return out;
}

// Training mode: one node; the batch statistics come back in `stats` (for the running update).
Var batch_norm_training(const Var& x, const Var& weight, const Var& bias, double eps, BatchStats& stats) {
  Tensor y = batch_norm_forward(x.value(), weight.defined() ? weight.value() : Tensor(), bias.defined() ? bias.value() : Tensor(),
                                eps, stats);
  const bool has_w = weight.defined(), has_b = bias.defined();
  std::vector<Var> inputs{x};
  if (has_w) inputs.push_back(weight);
  if (has_b) inputs.push_back(bias);
  return record("batch_norm", std::move(y), std::move(inputs), [stats, eps, has_w, has_b](const GradContext& c) {
    std::vector<Var> record_check(c.inputs.begin(), c.inputs.end());
    record_check.push_back(c.grad);
    if (should_record(record_check)) return batch_norm_backward_composite(c, has_w, has_b, eps);
    const std::size_t iw = 1, ib = has_w ? 2 : 1;
    BatchNormGrads g = batch_norm_backward(c.grad.value(), c.inputs[0].value(), has_w ? c.inputs[iw].value() : Tensor(), stats, eps,
                                           c.needs_grad(0), has_w && c.needs_grad(iw), has_b && c.needs_grad(ib));
    std::vector<Var> out(c.inputs.size());
    if (g.dx.defined()) out[0] = Var(g.dx);
    if (g.dw.defined()) out[iw] = Var(g.dw);
    if (g.db.defined()) out[ib] = Var(g.db);
    return out;
  });
}

// The per-channel factor weight / √(var + eps), on [C] vectors.
Var channel_scale(const Var& rstd, const Var& weight) { return weight.defined() ? rstd * weight : rstd; }

}  // namespace

Var batch_norm(const Var& x, Tensor running_mean, Tensor running_var, const Var& weight, const Var& bias, bool training,
               double momentum, double eps) {
  if (x.rank() < 2) fail("[batch_norm] expected [B, T, C] or [N, C], got {}", x.shape().str());
  const std::int64_t C = x.shape()[x.rank() - 1];
  const std::int64_t n = values_per_channel(x.shape());
  const Shape channel{C};
  for (const Var* p : {&weight, &bias})
    if (p->defined() && (!(p->shape() == channel) || p->dtype() != x.dtype()))
      fail("[batch_norm] expected affine parameters [{}] {} for input {}, got {} {}", C, dtype_name(x.dtype()), x.shape().str(),
           p->shape().str(), dtype_name(p->dtype()));
  for (const Tensor* t : {&running_mean, &running_var})
    if (t->defined() && (!(t->shape() == channel) || t->dtype() != x.dtype()))
      fail("[batch_norm] expected running statistics [{}] {} for input {}, got {} {}", C, dtype_name(x.dtype()), x.shape().str(),
           t->shape().str(), dtype_name(t->dtype()));
  if (running_mean.defined() != running_var.defined()) fail("[batch_norm] running_mean and running_var come together");

  if (training || !running_mean.defined()) {
    if (n < 2) fail("[batch_norm] expected more than one value per channel in training, got input {}", x.shape().str());
    BatchStats stats;
    Var y = batch_norm_training(x, weight, bias, eps, stats);
    if (training && running_mean.defined()) {
      NoGradGuard no_grad;
      const double unbias = static_cast<double>(n) / static_cast<double>(n - 1);
      scale_(running_mean, 1.0 - momentum);
      axpy_(running_mean, momentum, stats.mean);
      scale_(running_var, 1.0 - momentum);
      axpy_(running_var, momentum * unbias, stats.var);
    }
    return y;
  }
  // Eval: y = x·scale + shift with shift = bias − mean·scale, folded on [C] vectors. The
  // statistics are copies, so that a later in-place update of the running buffers can never
  // change what a recorded graph saw.
  Var mu(running_mean.clone());
  Var scale = channel_scale(Var(pow(add_scalar(running_var, eps), -0.5)), weight);
  Var shift = bias.defined() ? bias - mu * scale : -(mu * scale);
  return x * scale + shift;
}

// Batch statistics with Var ops only (no fused node): the reference the fused node is
// tested against.
Var batch_norm_reference(const Var& x, const Var& weight, const Var& bias, double eps) {
  const std::vector<int> axes = statistic_axes(x.rank());
  Var centred = x - mean(x, axes);
  Var y = centred * channel_scale(1.0 / sqrt(mean(square(centred), axes) + eps), weight);
  return bias.defined() ? y + bias : y;
}

BatchNorm1D::BatchNorm1D(std::int64_t channels, BatchNormOptions o) : channels_(channels), options_(o) {
  if (channels < 1) fail("[BatchNorm1D] the channel count must be positive, got {}", channels);
  if (!(o.eps > 0)) fail("[BatchNorm1D] eps must be positive, got {}", o.eps);
  if (o.momentum && !(*o.momentum >= 0.0 && *o.momentum <= 1.0)) fail("[BatchNorm1D] momentum must be in [0, 1], got {}", *o.momentum);
  if (o.affine) {
    weight_ = &register_parameter("weight", Tensor::ones({channels}, o.dtype));
    bias_ = &register_parameter("bias", Tensor::zeros({channels}, o.dtype));
  }
  if (o.track_running_stats) {
    running_mean_ = &register_buffer("running_mean", Tensor::zeros({channels}, o.dtype));
    running_var_ = &register_buffer("running_var", Tensor::ones({channels}, o.dtype));
    num_batches_tracked_ = &register_buffer("num_batches_tracked", Tensor::scalar(0.0, Dtype::f64));
  }
}

double BatchNorm1D::num_batches_tracked() const { return num_batches_tracked_ ? num_batches_tracked_->item() : 0.0; }

Var BatchNorm1D::apply(const Var& x, const Var& weight, const Var& bias) {
  if (x.rank() < 2 || x.shape()[x.rank() - 1] != channels_)
    fail("[BatchNorm1D] expected input [B, T, {}] or [N, {}], got {}", channels_, channels_, x.shape().str());
  if (x.dtype() != options_.dtype)
    fail("[BatchNorm1D] expected a {} input, got {}", dtype_name(options_.dtype), dtype_name(x.dtype()));
  const bool training = is_training();
  if ((training || !running_mean_) && values_per_channel(x.shape()) < 2)
    fail("[BatchNorm1D] expected more than one value per channel in training, got input {}", x.shape().str());
  double momentum = 0.0;
  if (training && num_batches_tracked_) {
    NoGradGuard no_grad;
    fill_(*num_batches_tracked_, num_batches_tracked_->item() + 1.0);
    momentum = options_.momentum ? *options_.momentum : 1.0 / num_batches_tracked_->item();
  }
  return batch_norm(x, running_mean_ ? *running_mean_ : Tensor(), running_var_ ? *running_var_ : Tensor(), weight, bias, training,
                    momentum, options_.eps);
}

Var BatchNorm1D::forward(const Var& x) { return apply(x, weight_ ? *weight_ : Var(), bias_ ? *bias_ : Var()); }

std::string BatchNorm1D::describe() const {
  std::string extra;
  if (options_.eps != 1e-5) extra += fmt::format(", eps {}", options_.eps);
  if (!options_.momentum) extra += ", cumulative average";
  else if (*options_.momentum != 0.1) extra += fmt::format(", momentum {}", *options_.momentum);
  if (!options_.affine) extra += ", no affine";
  if (!options_.track_running_stats) extra += ", batch statistics only";
  return fmt::format("BatchNorm1D({}{})", channels_, extra);
}

}  // namespace mograd
