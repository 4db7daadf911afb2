#include "layers/gru_kernels.h"

#include <cmath>
#include <memory>

#include "autograd/record.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_reduce.h"

namespace mograd {
namespace {

// What backward reads: the activated gates [B, 3H] (r, z, n) and gh_n [B, H].
struct GruSaved {
  Tensor gates, gh_n;
};

template <class T> T sigmoid_of(T v) { return T(1) / (T(1) + std::exp(-v)); }

// h' from gi and gh (both [B, 3H]) and h (null: zeros), saving the gates.
template <class T>
void forward_rows(const T* gi, const T* gh, const T* h, T* h_new, T* gates, T* gh_n, std::int64_t B, std::int64_t H) {
  for (std::int64_t b = 0; b < B; ++b) {
    const T *gi_b = gi + b * 3 * H, *gh_b = gh + b * 3 * H;
    T* g_b = gates + b * 3 * H;
    for (std::int64_t j = 0; j < H; ++j) {
      const T r = sigmoid_of(gi_b[j] + gh_b[j]), z = sigmoid_of(gi_b[H + j] + gh_b[H + j]);
      const T n = std::tanh(gi_b[2 * H + j] + r * gh_b[2 * H + j]);
      g_b[j] = r;
      g_b[H + j] = z;
      g_b[2 * H + j] = n;
      gh_n[b * H + j] = gh_b[2 * H + j];
      h_new[b * H + j] = (T(1) - z) * n + (h ? z * h[b * H + j] : T(0));
    }
  }
}

// dgi and dgh [B, 3H] and the direct part of dh (dh'⊙z; null when h is not wanted).
template <class T>
void backward_rows(const T* dy, const T* gates, const T* gh_n, const T* h, T* dgi, T* dgh, T* dh_direct, std::int64_t B,
                   std::int64_t H) {
  for (std::int64_t b = 0; b < B; ++b) {
    const T* g_b = gates + b * 3 * H;
    for (std::int64_t j = 0; j < H; ++j) {
      const std::int64_t k = b * H + j, row = b * 3 * H;
      const T r = g_b[j], z = g_b[H + j], n = g_b[2 * H + j], g = dy[k];
      const T dz = g * ((h ? h[k] : T(0)) - n), da_n = g * (T(1) - z) * (T(1) - n * n);
      const T da_r = da_n * gh_n[k] * r * (T(1) - r), da_z = dz * z * (T(1) - z);
      dgi[row + j] = dgh[row + j] = da_r;
      dgi[row + H + j] = dgh[row + H + j] = da_z;
      dgi[row + 2 * H + j] = da_n;
      dgh[row + 2 * H + j] = da_n * r;
      if (dh_direct) dh_direct[k] = g * z;
    }
  }
}

template <class T> const T* data_or_null(const Tensor& t) { return t.defined() ? t.data<T>() : nullptr; }

template <class T>
Tensor forward(const Tensor& gi, const Tensor& h, const Tensor& w_hh, const Tensor& b_hh, GruSaved& saved) {
  const std::int64_t B = gi.shape()[0], H = w_hh.shape()[0];
  const Tensor gh = h.defined() ? add(matmul(h, w_hh), b_hh) : broadcast_to(b_hh, {B, 3 * H});
  Tensor h_new = Tensor::empty({B, H}, gi.dtype());
  saved.gates = Tensor::empty({B, 3 * H}, gi.dtype());
  saved.gh_n = Tensor::empty({B, H}, gi.dtype());
  forward_rows<T>(gi.data<T>(), gh.data<T>(), data_or_null<T>(h), h_new.data<T>(), saved.gates.data<T>(),
                  saved.gh_n.data<T>(), B, H);
  return h_new;
}

// Gradients for gi, h, w_hh, b_hh (undefined where not wanted or deferred).
template <class T> std::vector<Tensor> backward(const GradContext& c, const GruSaved& saved) {
  const Tensor& dy = c.grad.value();
  const Tensor& w_hh = c.inputs[2].value();
  const bool has_h = c.inputs[1].defined();
  const Tensor h = has_h ? c.inputs[1].value() : Tensor();
  const std::int64_t B = dy.shape()[0], H = dy.shape()[1];
  Tensor dgi = Tensor::empty({B, 3 * H}, dy.dtype()), dgh = Tensor::empty({B, 3 * H}, dy.dtype());
  const bool want_h = has_h && c.needs_grad(1);
  Tensor dh = want_h ? Tensor::empty({B, H}, dy.dtype()) : Tensor();
  backward_rows<T>(dy.data<T>(), saved.gates.data<T>(), saved.gh_n.data<T>(), data_or_null<T>(h), dgi.data<T>(),
                   dgh.data<T>(), want_h ? dh.data<T>() : nullptr, B, H);
  std::vector<Tensor> out(4);
  if (c.needs_grad(0)) out[0] = dgi;
  if (want_h) out[1] = add(dh, matmul(dgh, w_hh, false, true));
  if (has_h && c.can_defer(2)) {
    c.defer_outer(2, h, dgh);
  } else if (c.needs_grad(2)) {
    out[2] = has_h ? matmul(h, dgh, true, false) : Tensor::zeros(w_hh.shape(), w_hh.dtype());
  }
  if (c.needs_grad(3)) out[3] = sum(dgh, {0});
  return out;
}

}  // namespace

Var gru_cell_fused(const Var& gi, const Var& h, const Var& w_hh, const Var& b_hh) {
  if (gi.rank() != 2 || w_hh.rank() != 2 || gi.size(1) != w_hh.size(1) || w_hh.size(1) != 3 * w_hh.size(0))
    fail("[gru_cell_fused] expected gi [B, 3H] and w_hh [H, 3H], got {} and {}", gi.shape().str(), w_hh.shape().str());
  auto saved = std::make_shared<GruSaved>();
  const bool f64 = gi.dtype() == Dtype::f64;
  const Tensor h_value = h.defined() ? h.value() : Tensor();
  Tensor y = f64 ? forward<double>(gi.value(), h_value, w_hh.value(), b_hh.value(), *saved)
                 : forward<float>(gi.value(), h_value, w_hh.value(), b_hh.value(), *saved);
  return record_first_order("gru_cell_fused", std::move(y), {gi, h, w_hh, b_hh}, [saved, f64](const GradContext& c) {
    return f64 ? backward<double>(c, *saved) : backward<float>(c, *saved);
  });
}

}  // namespace mograd
