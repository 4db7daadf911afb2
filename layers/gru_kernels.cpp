#include "layers/gru_kernels.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <utility>

#include "autograd/record.h"
#include "layers/gate_packets.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_reduce.h"
#include "tensor/ops_shape.h"

namespace mograd {
namespace {

// What backward reads, time-major: the activated gates r, z, n [T, B, 3H], gh_n [T, B, H]
// (h·W_hn + b_hn) and the h each step started from [T, B, H].
struct GruSaved {
  Tensor gates, gh_n, hprev;
};

// The rows run on SIMD packets over units j (layers/gate_packets.h): σ and tanh are most
// of a step's work besides its product.
template <class T> using P = simd::Packet<T>;
template <class T> P<T> at(const T* p, std::int64_t j, std::int64_t m) { return simd::load_first(p + j, m); }

// One step's rows: gi, gh (h·W_hh without bias; null when h is zeros) [B, 3H] -> h_new [B, H],
// saving the gates and gh_n for backward (unless both are null: inference).
template <class T>
void forward_rows(const T* gi, const T* gh, const T* bias, const T* h, T* h_new, T* gates, T* gh_n, std::int64_t B,
                  std::int64_t H) {
  using K = GatePackets<T>;
  const P<T> one = simd::ei::pset1<P<T>>(T(1));
  for (std::int64_t b = 0; b < B; ++b) {
    const T *gi_b = gi + b * 3 * H, *gh_b = gh ? gh + b * 3 * H : nullptr, *h_b = h + b * H;
    T *g_b = gates ? gates + b * 3 * H : nullptr, *hn_b = gh_n ? gh_n + b * H : nullptr, *y_b = h_new + b * H;
    for (std::int64_t j = 0; j < H; j += K::L) {
      const std::int64_t m = std::min<std::int64_t>(K::L, H - j);
      P<T> hr = at(bias, j, m), hz = at(bias, H + j, m), hn = at(bias, 2 * H + j, m);
      if (gh_b) {
        hr = simd::ei::padd(hr, at(gh_b, j, m));
        hz = simd::ei::padd(hz, at(gh_b, H + j, m));
        hn = simd::ei::padd(hn, at(gh_b, 2 * H + j, m));
      }
      const P<T> r = K::sigmoid(simd::ei::padd(at(gi_b, j, m), hr));
      const P<T> z = K::sigmoid(simd::ei::padd(at(gi_b, H + j, m), hz));
      const P<T> n = K::tanh(simd::ei::padd(at(gi_b, 2 * H + j, m), simd::ei::pmul(r, hn)));
      const P<T> y = simd::ei::padd(simd::ei::pmul(simd::ei::psub(one, z), n), simd::ei::pmul(z, at(h_b, j, m)));
      if (gates) {
        simd::store_first(g_b + j, r, m);
        simd::store_first(g_b + H + j, z, m);
        simd::store_first(g_b + 2 * H + j, n, m);
        simd::store_first(hn_b + j, hn, m);
      }
      simd::store_first(y_b + j, y, m);
    }
  }
}

// One step back: dy + dh_next is dh' -> dgi, dgh [B, 3H] and dh'⊙z into dh_direct.
template <class T>
void backward_rows(const T* dy, const T* dh_next, const T* gates, const T* gh_n, const T* h, T* dgi, T* dgh,
                   T* dh_direct, std::int64_t B, std::int64_t H) {
  using K = GatePackets<T>;
  namespace ei = simd::ei;
  const P<T> one = ei::pset1<P<T>>(T(1));
  for (std::int64_t b = 0; b < B; ++b) {
    const std::int64_t row = b * 3 * H, k = b * H;
    for (std::int64_t j = 0; j < H; j += K::L) {
      const std::int64_t m = std::min<std::int64_t>(K::L, H - j);
      const P<T> r = at(gates + row, j, m), z = at(gates + row, H + j, m), n = at(gates + row, 2 * H + j, m);
      const P<T> g = ei::padd(at(dy + k, j, m), at(dh_next + k, j, m));
      const P<T> dz = ei::pmul(g, ei::psub(at(h + k, j, m), n));
      const P<T> da_n = ei::pmul(ei::pmul(g, ei::psub(one, z)), ei::psub(one, ei::pmul(n, n)));
      const P<T> da_r = ei::pmul(ei::pmul(da_n, at(gh_n + k, j, m)), ei::pmul(r, ei::psub(one, r)));
      const P<T> da_z = ei::pmul(dz, ei::pmul(z, ei::psub(one, z)));
      simd::store_first(dgi + row + j, da_r, m);
      simd::store_first(dgh + row + j, da_r, m);
      simd::store_first(dgi + row + H + j, da_z, m);
      simd::store_first(dgh + row + H + j, da_z, m);
      simd::store_first(dgi + row + 2 * H + j, da_n, m);
      simd::store_first(dgh + row + 2 * H + j, ei::pmul(da_n, r), m);
      simd::store_first(dh_direct + k + j, ei::pmul(g, z), m);
    }
  }
}

// The node's inputs, in gru_fused's order.
enum GruInput : std::size_t { kGi, kH0, kWhh, kBhh, kGruInputs };

// Step t of the time loop (in time order: T−1 first when reverse).
std::int64_t time_at(std::int64_t step, std::int64_t T, bool reverse) { return reverse ? T - 1 - step : step; }

template <class T>
Tensor forward(const Tensor& gi_bt, const Tensor& h0, const Tensor& w_hh, const Tensor& b_hh, bool reverse,
               GruSaved& saved) {
  const std::int64_t B = gi_bt.shape()[0], T_ = gi_bt.shape()[1], H = w_hh.shape()[0];
  const Tensor gi = permute(gi_bt, {1, 0, 2});  // [T, B, 3H]
  const Dtype dt = gi.dtype();
  saved.gates = Tensor::empty({T_, B, 3 * H}, dt);
  saved.gh_n = Tensor::empty({T_, B, H}, dt);
  saved.hprev = Tensor::empty({T_, B, H}, dt);
  Tensor y = Tensor::empty({T_, B, H}, dt), gh = Tensor::empty({B, 3 * H}, dt);
  const Tensor y_steps = y.reshape({T_, B * H});
  Tensor h = h0.defined() ? h0 : Tensor::zeros({B, H}, dt);
  const std::size_t step_bytes = static_cast<std::size_t>(B * H) * sizeof(T);
  for (std::int64_t s = 0; s < T_; ++s) {
    const std::int64_t t = time_at(s, T_, reverse);
    const bool zeros = s == 0 && !h0.defined();
    if (!zeros) matmul_into(gh, h, w_hh, false, false, 0.0);
    std::memcpy(saved.hprev.data<T>() + t * B * H, h.data<T>(), step_bytes);
    Tensor h_new = y_steps.narrow_rows(t, t + 1).reshape({B, H});  // h_t written where y keeps it
    forward_rows<T>(gi.data<T>() + t * B * 3 * H, zeros ? nullptr : gh.data<T>(), b_hh.data<T>(), h.data<T>(),
                    h_new.data<T>(), saved.gates.data<T>() + t * B * 3 * H, saved.gh_n.data<T>() + t * B * H, B, H);
    h = h_new;
  }
  return permute(y, {1, 0, 2});
}

// Gradients for gi, h0, w_hh, b_hh (undefined where not wanted or deferred).
template <class T> std::vector<Tensor> backward(const GradContext& c, const GruSaved& saved, bool reverse) {
  const Tensor dy = permute(c.grad.value(), {1, 0, 2});  // [T, B, H]
  const Tensor& w_hh = c.inputs[kWhh].value();
  const std::int64_t T_ = dy.shape()[0], B = dy.shape()[1], H = dy.shape()[2];
  const Dtype dt = dy.dtype();
  Tensor dgi = Tensor::empty({T_, B, 3 * H}, dt), dgh = Tensor::empty({T_, B, 3 * H}, dt);
  const Tensor dgh_steps = dgh.reshape({T_, B * 3 * H});
  // dh from step t+1 and the one step t sends back: two buffers, swapped each step.
  Tensor dh = Tensor::zeros({B, H}, dt), dh_prev = Tensor::empty({B, H}, dt);
  for (std::int64_t s = T_ - 1; s >= 0; --s) {
    const std::int64_t t = time_at(s, T_, reverse);
    Tensor dgh_t = dgh_steps.narrow_rows(t, t + 1).reshape({B, 3 * H});  // written where dgh keeps it
    backward_rows<T>(dy.data<T>() + t * B * H, dh.data<T>(), saved.gates.data<T>() + t * B * 3 * H,
                     saved.gh_n.data<T>() + t * B * H, saved.hprev.data<T>() + t * B * H,
                     dgi.data<T>() + t * B * 3 * H, dgh_t.data<T>(), dh_prev.data<T>(), B, H);
    matmul_into(dh_prev, dgh_t, w_hh, false, true, 1.0);  // + dgh·W_hhᵀ
    std::swap(dh, dh_prev);
  }
  std::vector<Tensor> out(kGruInputs);
  if (c.needs_grad(kGi)) out[kGi] = permute(dgi, {1, 0, 2});
  if (c.needs_grad(kH0)) out[kH0] = dh;
  const Tensor hprev_rows = saved.hprev.reshape({T_ * B, H}), dgh_rows = dgh.reshape({T_ * B, 3 * H});
  if (c.can_defer(kWhh)) c.defer_outer(kWhh, hprev_rows, dgh_rows);
  else if (c.needs_grad(kWhh)) out[kWhh] = matmul(hprev_rows, dgh_rows, true, false);
  if (c.needs_grad(kBhh)) out[kBhh] = sum(dgh_rows, {0});
  return out;
}

}  // namespace

Var gru_fused(const Var& gi, const Var& h0, const Var& w_hh, const Var& b_hh, bool reverse) {
  if (gi.rank() != 3 || w_hh.rank() != 2 || gi.size(2) != w_hh.size(1) || w_hh.size(1) != 3 * w_hh.size(0))
    fail("[gru_fused] expected gi [B, T, 3H] and w_hh [H, 3H], got {} and {}", gi.shape().str(), w_hh.shape().str());
  auto saved = std::make_shared<GruSaved>();
  const bool f64 = gi.dtype() == Dtype::f64;
  const Tensor h_value = h0.defined() ? h0.value() : Tensor();
  Tensor y = f64 ? forward<double>(gi.value(), h_value, w_hh.value(), b_hh.value(), reverse, *saved)
                 : forward<float>(gi.value(), h_value, w_hh.value(), b_hh.value(), reverse, *saved);
  return record_first_order("gru_fused", std::move(y), {gi, h0, w_hh, b_hh} /* GruInput */, [saved, f64, reverse](const GradContext& c) {
    return f64 ? backward<double>(c, *saved, reverse) : backward<float>(c, *saved, reverse);
  });
}

void gru_gate_step(const float* gi, const float* gh, const float* b_hh, const float* h, float* h_new, std::int64_t H) {
  forward_rows<float>(gi, gh, b_hh, h, h_new, nullptr, nullptr, 1, H);
}

}  // namespace mograd
