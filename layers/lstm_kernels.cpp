// The fused LSTM kernels (the math and the layout are in lstm_kernels.h).
#include "layers/lstm_kernels.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <type_traits>

#include "autograd/record.h"
#include "layers/gate_packets.h"
#include "tensor/eigen_map.h"
#include "tensor/error.h"
#include "tensor/parallel.h"
#include "tensor/simd.h"
#include "tensor/tile_gemm.h"

namespace mograd {
namespace {

namespace ei = Eigen::internal;

// The gate math runs on explicit packets (layers/gate_packets.h).
template <class T> using Packets = GatePackets<T>;

// --- the products ------------------------------------------------------------------------
// Every product of the layer (the input projection of all steps, h·W_hh per step, da·W_hhᵀ
// per step, dx and the weight gradients over all steps) is one of tensor/tile_gemm.h's
// register-tiled kernels: W read in place (per step it is the same matrix, and at B ≈ 32
// rows repacking it every step would cost as much as the product), and the same bits
// however the rows and columns are split among threads.

// Below this many multiply-adds a product stays on one thread.
constexpr std::int64_t kPieceWork = 1 << 16;

// --- the gate math ---------------------------------------------------------------------
// One row of the forward gate pass over units [u0, u1): a holds the pre-activations
// (x·W_ih + h·W_hh) and receives the activated gates; cp is c_{t−1} (null: zeros); h_next,
// when not null, receives a copy of h for the next step's product.
template <class T>
inline void gate_row(T* a, const T* bias, const T* cp, T* c, T* tc, T* h, T* h_next, std::int64_t H, std::int64_t u0,
                     std::int64_t u1) {
  using K = Packets<T>;
  using P = typename K::P;
  for (std::int64_t j = u0; j < u1; j += K::L) {
    const std::int64_t m = std::min<std::int64_t>(K::L, u1 - j);
    const P i = K::sigmoid(ei::padd(simd::load_first(a + j, m), simd::load_first(bias + j, m)));
    const P f = K::sigmoid(ei::padd(simd::load_first(a + H + j, m), simd::load_first(bias + H + j, m)));
    const P g = K::tanh(ei::padd(simd::load_first(a + 2 * H + j, m), simd::load_first(bias + 2 * H + j, m)));
    const P o = K::sigmoid(ei::padd(simd::load_first(a + 3 * H + j, m), simd::load_first(bias + 3 * H + j, m)));
    const P ig = ei::pmul(i, g);
    const P cn = cp ? ei::padd(ei::pmul(f, simd::load_first(cp + j, m)), ig) : ig;
    const P tcn = K::tanh(cn);
    const P hn = ei::pmul(o, tcn);
    simd::store_first(a + j, i, m);
    simd::store_first(a + H + j, f, m);
    simd::store_first(a + 2 * H + j, g, m);
    simd::store_first(a + 3 * H + j, o, m);
    simd::store_first(c + j, cn, m);
    simd::store_first(tc + j, tcn, m);
    simd::store_first(h + j, hn, m);
    if (h_next) simd::store_first(h_next + j, hn, m);
  }
}

// One row of the backward gate pass over units [u0, u1) (see lstm_kernels.h for the
// formulas). dh_rec holds da_{t+1}·W_hhᵀ and dc the cell gradient from step t+1 (both
// ignored at the last step, where dc starts from dy_c: the final cell's gradient, or zeros
// when null); dc receives dc_{t−1}. da receives the pre-activation gradients, db adds them.
template <class T>
inline void backward_row(const T* a, const T* tc, const T* cp, const T* dy_h, const T* dy_c, const T* dh_rec, T* dc,
                         T* da, T* db, bool last, std::int64_t H, std::int64_t u0, std::int64_t u1) {
  using K = Packets<T>;
  using P = typename K::P;
  const P one = ei::pset1<P>(T(1));
  for (std::int64_t j = u0; j < u1; j += K::L) {
    const std::int64_t m = std::min<std::int64_t>(K::L, u1 - j);
    const P i = simd::load_first(a + j, m), f = simd::load_first(a + H + j, m), g = simd::load_first(a + 2 * H + j, m), o = simd::load_first(a + 3 * H + j, m);
    const P t = simd::load_first(tc + j, m);
    P dh = simd::load_first(dy_h + j, m);
    if (!last) dh = ei::padd(simd::load_first(dh_rec + j, m), dh);
    P dcv = ei::pmul(ei::pmul(dh, o), ei::psub(one, ei::pmul(t, t)));
    if (!last) dcv = ei::padd(simd::load_first(dc + j, m), dcv);
    else if (dy_c) dcv = ei::padd(simd::load_first(dy_c + j, m), dcv);
    const P di = ei::pmul(ei::pmul(ei::pmul(dcv, g), i), ei::psub(one, i));
    const P df = cp ? ei::pmul(ei::pmul(ei::pmul(dcv, simd::load_first(cp + j, m)), f), ei::psub(one, f)) : ei::pset1<P>(T(0));
    const P dg = ei::pmul(ei::pmul(dcv, i), ei::psub(one, ei::pmul(g, g)));
    const P dout = ei::pmul(ei::pmul(ei::pmul(dh, t), o), ei::psub(one, o));
    simd::store_first(dc + j, ei::pmul(dcv, f), m);
    const P grads[4] = {di, df, dg, dout};
    for (int q = 0; q < 4; ++q) {
      simd::store_first(da + q * H + j, grads[q], m);
      simd::store_first(db + q * H + j, ei::padd(simd::load_first(db + q * H + j, m), grads[q]), m);
    }
  }
}

// body(r0, r1) over row ranges of [0, rows) split over the threads, for products made with
// tile_gemm (whose bits do not depend on the split); `per_row` is the work of one row.
template <class F> void parallel_rows(std::int64_t rows, std::int64_t per_row, F&& body) {
  parallel_for(rows, std::max<std::int64_t>(1, kPieceWork / std::max<std::int64_t>(per_row, 1)), body);
}

// Below this many multiply-adds per step (B·H·4H per direction) the time loop stays on
// one thread: a barrier per step costs more than the split saves. A streamed frame (batch
// 1, H 128: exactly 1 << 16) must stay below it, batches of 4 and more above it;
// `mograd bench stream --threads 2` against `--threads 1` shows the difference.
constexpr std::int64_t kParallelStepWork = 1 << 18;

struct Geometry {
  std::int64_t B, T, In, H, D, Tout;
  // Distances between the rows of one step (consecutive b) in each buffer.
  std::int64_t gate_stride() const { return T * D * 4 * H; }
  std::int64_t state_stride() const { return T * D * H; }
  // Offsets of row (b, t) of direction d.
  std::int64_t gate_at(std::int64_t b, std::int64_t t, std::int64_t d) const { return ((b * T + t) * D + d) * 4 * H; }
  std::int64_t state_at(std::int64_t b, std::int64_t t, std::int64_t d) const { return ((b * T + t) * D + d) * H; }
  std::int64_t out_at(std::int64_t b, std::int64_t t, std::int64_t d) const { return ((b * Tout + t) * D + d) * H; }
};

// The time index of step s of direction d.
inline std::int64_t time_of(const Geometry& g, bool reverse, std::int64_t s) { return reverse ? g.T - 1 - s : s; }

// How the time loop is split: `lanes` pieces of work per step, lane k being direction
// k / per_dir and that direction's units [unit_begin(k), unit_end(k)). With `threads` > 1
// every lane is a thread of one parallel region; otherwise the lanes run one after the
// other. The split only changes which thread computes an output, never how: each output
// element sees the same operations in the same order at every thread count.
struct Lanes {
  int lanes = 1, per_dir = 1, threads = 1;
  std::int64_t H = 0;
  int dir(int k) const { return k / per_dir; }
  // Boundaries fall on whole SIMD packets (16 floats), so every element keeps its place in a
  // packet at any thread count.
  std::int64_t bound(int r) const { return r >= per_dir ? H : H * r / per_dir / 16 * 16; }
  std::int64_t unit_begin(int k) const { return bound(k % per_dir); }
  std::int64_t unit_end(int k) const { return bound(k % per_dir + 1); }
};

Lanes plan_lanes(const Geometry& g) {
  Lanes p;
  p.H = g.H;
  int nt = omp_in_parallel() ? 1 : num_threads();
  bool parallel = nt >= 2 && g.B * g.H * 4 * g.H >= kParallelStepWork;
  if (!parallel || nt < g.D) {
    p.per_dir = 1;
    p.lanes = static_cast<int>(g.D);
    p.threads = 1;
    return p;
  }
  p.per_dir = std::max<int>(1, nt / static_cast<int>(g.D));
  if (g.H < 32 * p.per_dir) p.per_dir = 1;  // too few units to cut into packets
  p.lanes = static_cast<int>(g.D) * p.per_dir;
  p.threads = p.lanes;
  return p;
}

// Runs step(lane, s) for s = 0..steps−1 and every lane, each step finished by all lanes
// before the next begins. Nothing inside may throw (the kernels only compute).
template <class Step> void run_steps(const Lanes& lanes, std::int64_t steps, Step&& step) {
  if (lanes.threads == 1) {
    for (std::int64_t s = 0; s < steps; ++s)
      for (int k = 0; k < lanes.lanes; ++k) step(k, s);
    return;
  }
#pragma omp parallel num_threads(lanes.threads)
  {
    const int k = omp_get_thread_num();
    for (std::int64_t s = 0; s < steps; ++s) {
      if (k < lanes.lanes) step(k, s);
#pragma omp barrier
    }
  }
}

void check_direction(const LstmDirection& d, const Geometry& g, Dtype dtype) {
  auto expect = [&](const Tensor& t, const Shape& s, const char* what) {
    if (!(t.shape() == s)) fail("[lstm_fused] expected {} {}, got {}", what, s.str(), t.shape().str());
    if (t.dtype() != dtype) fail("[lstm_fused] {} is {}, the input is {}", what, dtype_name(t.dtype()), dtype_name(dtype));
  };
  expect(d.w_ih, {g.In, 4 * g.H}, "w_ih");
  expect(d.w_hh, {g.H, 4 * g.H}, "w_hh");
  expect(d.b_ih, {4 * g.H}, "b_ih");
  expect(d.b_hh, {4 * g.H}, "b_hh");
  if (d.h0.defined()) expect(d.h0, {g.B, g.H}, "h0");
  if (d.c0.defined()) expect(d.c0, {g.B, g.H}, "c0");
}

Geometry geometry(const Tensor& x, std::span<const LstmDirection> dirs, bool final_cell) {
  if (x.rank() != 3) fail("[lstm_fused] expected x [B, T, in], got {}", x.shape().str());
  if (dirs.size() < 1 || dirs.size() > 2) fail("[lstm_fused] expected 1 or 2 directions, got {}", dirs.size());
  Geometry g{x.size(0), x.size(1), x.size(2), dirs[0].w_hh.rank() == 2 ? dirs[0].w_hh.size(0) : 0,
             static_cast<std::int64_t>(dirs.size()), 0};
  g.Tout = g.T + (final_cell ? 1 : 0);
  if (g.T < 1 || g.B < 1) fail("[lstm_fused] expected at least one sequence of one step, got x {}", x.shape().str());
  if (g.H < 1) fail("[lstm_fused] expected w_hh [H, 4H], got {}", dirs[0].w_hh.shape().str());
  for (const LstmDirection& d : dirs) check_direction(d, g, x.dtype());
  return g;
}

template <class T>
void forward_impl(const Geometry& g, const T* x, std::span<const LstmDirection> dirs, bool final_cell, T* y, T* gates,
                  T* cells, T* tanh_cells, T* hprev) {
  const std::int64_t B = g.B, H = g.H, G4 = 4 * H, BT = B * g.T;
  // The input projection of every step, per direction: one product into the gate buffer,
  // its rows split over the threads.
  for (std::int64_t d = 0; d < g.D; ++d) {
    const T* w = dirs[d].w_ih.data<T>();
    parallel_rows(BT, g.In * G4, [&](std::int64_t r0, std::int64_t r1) {
      tile_gemm<T>(Into::overwrite, r1 - r0, G4, g.In, StridedA<T>{x + r0 * g.In, g.In, 1}, w, G4, gates + r0 * g.D * G4 + d * G4, g.D * G4);
    });
  }
  // b_ih + b_hh, added in the gate pass; h0 (or zeros) as the first step's h_prev.
  std::vector<T> bias(static_cast<std::size_t>(g.D * G4));
  for (std::int64_t d = 0; d < g.D; ++d) {
    const T *bi = dirs[d].b_ih.data<T>(), *bh = dirs[d].b_hh.data<T>();
    for (std::int64_t j = 0; j < G4; ++j) bias[d * G4 + j] = bi[j] + bh[j];
    const std::int64_t t0 = time_of(g, dirs[d].reverse, 0);
    for (std::int64_t b = 0; b < B; ++b) {
      T* dst = hprev + g.state_at(b, t0, d);
      if (dirs[d].h0.defined()) std::copy_n(dirs[d].h0.data<T>() + b * H, H, dst);
      else std::fill_n(dst, H, T(0));
    }
  }

  const Lanes lanes = plan_lanes(g);
  run_steps(lanes, g.T, [&](int k, std::int64_t s) {
    const std::int64_t d = lanes.dir(k), u0 = lanes.unit_begin(k), u1 = lanes.unit_end(k), n = u1 - u0;
    if (n <= 0) return;
    const LstmDirection& dir = dirs[d];
    const std::int64_t t = time_of(g, dir.reverse, s);
    const std::int64_t t_prev = time_of(g, dir.reverse, s - 1), t_next = time_of(g, dir.reverse, s + 1);
    // a_t += h_{t−1}·W_hh, for this lane's gate columns.
    if (s > 0 || dir.h0.defined()) {
      const T* hp = hprev + g.state_at(0, t, d);
      const T* w = dir.w_hh.data<T>();
      T* a = gates + g.gate_at(0, t, d);
      if (n == H) {
        tile_gemm<T>(Into::add, B, G4, H, StridedA<T>{hp, g.state_stride(), 1}, w, G4, a, g.gate_stride());
      } else {
        for (std::int64_t q = 0; q < 4; ++q)
          tile_gemm<T>(Into::add, B, n, H, StridedA<T>{hp, g.state_stride(), 1}, w + q * H + u0, G4, a + q * H + u0, g.gate_stride());
      }
    }
    // The gate math, one pass over this lane's units of every row.
    const T* bs = bias.data() + d * G4;
    for (std::int64_t b = 0; b < B; ++b) {
      const T* cp = s > 0 ? cells + g.state_at(b, t_prev, d) : (dir.c0.defined() ? dir.c0.data<T>() + b * H : nullptr);
      gate_row<T>(gates + g.gate_at(b, t, d), bs, cp, cells + g.state_at(b, t, d), tanh_cells + g.state_at(b, t, d),
                  y + g.out_at(b, t, d), s + 1 < g.T ? hprev + g.state_at(b, t_next, d) : nullptr, H, u0, u1);
    }
  });

  if (final_cell)
    for (std::int64_t d = 0; d < g.D; ++d) {
      const std::int64_t t_last = time_of(g, dirs[d].reverse, g.T - 1);
      for (std::int64_t b = 0; b < B; ++b) std::copy_n(cells + g.state_at(b, t_last, d), H, y + g.out_at(b, g.T, d));
    }
}

template <class T>
void backward_impl(const Geometry& g, const T* dy, const T* x, std::span<const LstmDirection> dirs, bool final_cell,
                   const LstmSaved& saved, T* dx, std::span<LstmParts<Tensor>> grads,
                   std::span<const LstmParts<bool>> wanted, Tensor* da_out) {
  const std::int64_t B = g.B, H = g.H, G4 = 4 * H, BT = B * g.T;
  const Dtype dt = saved.gates.dtype();
  const T* gates = saved.gates.data<T>();
  const T* cells = saved.cells.data<T>();
  const T* tanh_cells = saved.tanh_cells.data<T>();
  const T* hprev = saved.hprev.data<T>();
  // da of every step (the pre-activation gradients), the running dc, dh from step t+1 and
  // Σ da (the bias gradient, summed per lane while da is in cache).
  Tensor da_t = Tensor::empty({B, g.T, g.D * G4}, dt);
  Tensor dc_t = Tensor::empty({B, g.D * H}, dt);
  Tensor dh_t = Tensor::empty({B, g.D * H}, dt);
  Tensor db_t = Tensor::zeros({g.D * G4}, dt);
  T *da = da_t.data<T>(), *dc_run = dc_t.data<T>(), *dh_run = dh_t.data<T>(), *db = db_t.data<T>();
  if (da_out) *da_out = da_t;
  const std::int64_t run_stride = g.D * H;
  // Products with W_hhᵀ and W_ihᵀ: with few rows (the one-step cell), tile_gemm_bt on W in
  // place; with many, transposed copies W_hhᵀ [4H, H], W_ihᵀ [4H, in] made once and the
  // faster tile_gemm (the copies cost about what 64 rows of products save). Chosen by size alone,
  // never by the thread count.
  const bool use_dot = BT < 64;
  std::vector<Tensor> w_hh_t(static_cast<std::size_t>(g.D));
  if (!use_dot) for (std::int64_t d = 0; d < g.D; ++d) {
    w_hh_t[d] = Tensor::empty({G4, H}, dt);
    as_matrix<T>(w_hh_t[d], G4, H) = ConstMatrixMap<T>(dirs[d].w_hh.data<T>(), H, G4).transpose();
  }

  const Lanes lanes = plan_lanes(g);
  run_steps(lanes, g.T, [&](int k, std::int64_t step) {
    const std::int64_t d = lanes.dir(k), u0 = lanes.unit_begin(k), u1 = lanes.unit_end(k), n = u1 - u0;
    if (n <= 0) return;
    const LstmDirection& dir = dirs[d];
    const std::int64_t s = g.T - 1 - step;  // forward step index, walked backwards
    const std::int64_t t = time_of(g, dir.reverse, s);
    const std::int64_t t_prev = time_of(g, dir.reverse, s - 1), t_next = time_of(g, dir.reverse, s + 1);
    const bool last = s == g.T - 1;
    // dh from the step after: da_{t_next}·W_hhᵀ for this lane's units.
    if (!last) {
      if (use_dot)
        tile_gemm_bt<T>(false, B, n, G4, da + g.gate_at(0, t_next, d), g.gate_stride(), dir.w_hh.data<T>() + u0 * G4, G4, dh_run + d * H + u0, run_stride);
      else
        tile_gemm<T>(Into::overwrite, B, n, G4, StridedA<T>{da + g.gate_at(0, t_next, d), g.gate_stride(), 1}, w_hh_t[d].data<T>() + u0, H, dh_run + d * H + u0, run_stride);
    }
    for (std::int64_t b = 0; b < B; ++b) {
      const T* cp = s > 0 ? cells + g.state_at(b, t_prev, d) : (dir.c0.defined() ? dir.c0.data<T>() + b * H : nullptr);
      const T* dy_c = last && final_cell ? dy + g.out_at(b, g.T, d) : nullptr;
      backward_row<T>(gates + g.gate_at(b, t, d), tanh_cells + g.state_at(b, t, d), cp, dy + g.out_at(b, t, d), dy_c,
                      dh_run + b * run_stride + d * H, dc_run + b * run_stride + d * H, da + g.gate_at(b, t, d),
                      db + d * G4, last, H, u0, u1);
    }
  });

  // The weight and input gradients: one product each over all steps.
  for (std::int64_t d = 0; d < g.D; ++d) {
    const LstmParts<bool>& want = wanted[d];
    LstmParts<Tensor>& out = grads[d];
    const LstmDirection& dir = dirs[d];
    if (want.w_ih) {
      out.w_ih = Tensor::empty({g.In, G4}, dt);
      tile_gemm_at<T>(g.In, G4, BT, x, g.In, da + d * G4, g.D * G4, out.w_ih.data<T>(), G4);
    }
    if (want.w_hh) {
      out.w_hh = Tensor::empty({H, G4}, dt);
      tile_gemm_at<T>(H, G4, BT, hprev + d * H, g.D * H, da + d * G4, g.D * G4, out.w_hh.data<T>(), G4);
    }
    if (want.b_ih || want.b_hh) {
      Tensor bias_grad = db_t.narrow_rows(d * G4, (d + 1) * G4);
      if (want.b_ih && want.b_hh) {
        out.b_ih = bias_grad;
        out.b_hh = bias_grad.clone();  // two leaves, two buffers: an in-place update of one must not touch the other
      } else if (want.b_ih) {
        out.b_ih = bias_grad;
      } else {
        out.b_hh = bias_grad;
      }
    }
    if (want.h0) {
      const std::int64_t t0 = time_of(g, dir.reverse, 0);
      out.h0 = Tensor::empty({B, H}, dt);
      const T* a0 = da + g.gate_at(0, t0, d);
      if (use_dot) tile_gemm_bt<T>(false, B, H, G4, a0, g.gate_stride(), dir.w_hh.data<T>(), G4, out.h0.data<T>(), H);
      else tile_gemm<T>(Into::overwrite, B, H, G4, StridedA<T>{a0, g.gate_stride(), 1}, w_hh_t[d].data<T>(), H, out.h0.data<T>(), H);
    }
    if (want.c0) {
      out.c0 = Tensor::empty({B, H}, dt);
      T* c0 = out.c0.data<T>();
      for (std::int64_t b = 0; b < B; ++b) std::copy_n(dc_run + b * run_stride + d * H, H, c0 + b * H);
    }
  }
  if (dx && use_dot) {
    // dx = Σ_d da_d·W_ih,dᵀ.
    parallel_rows(BT, g.D * G4 * g.In, [&](std::int64_t r0, std::int64_t r1) {
      for (std::int64_t d = 0; d < g.D; ++d) {
        const T* a = da + r0 * g.D * G4 + d * G4;
        if (d == 0) tile_gemm_bt<T>(false, r1 - r0, g.In, G4, a, g.D * G4, dirs[d].w_ih.data<T>(), G4, dx + r0 * g.In, g.In);
        else tile_gemm_bt<T>(true, r1 - r0, g.In, G4, a, g.D * G4, dirs[d].w_ih.data<T>(), G4, dx + r0 * g.In, g.In);
      }
    });
  } else if (dx) {
    // dx = Σ_d da_d·W_ih,dᵀ, with W_ih,dᵀ [4H, in] made once.
    std::vector<Tensor> w_ih_t(static_cast<std::size_t>(g.D));
    for (std::int64_t d = 0; d < g.D; ++d) {
      w_ih_t[d] = Tensor::empty({G4, g.In}, dt);
      as_matrix<T>(w_ih_t[d], G4, g.In) = ConstMatrixMap<T>(dirs[d].w_ih.data<T>(), g.In, G4).transpose();
    }
    parallel_rows(BT, g.D * G4 * g.In, [&](std::int64_t r0, std::int64_t r1) {
      for (std::int64_t d = 0; d < g.D; ++d) {
        const T* a = da + r0 * g.D * G4 + d * G4;
        if (d == 0) tile_gemm<T>(Into::overwrite, r1 - r0, g.In, G4, StridedA<T>{a, g.D * G4, 1}, w_ih_t[d].data<T>(), g.In, dx + r0 * g.In, g.In);
        else tile_gemm<T>(Into::add, r1 - r0, g.In, G4, StridedA<T>{a, g.D * G4, 1}, w_ih_t[d].data<T>(), g.In, dx + r0 * g.In, g.In);
      }
    });
  }
}

}  // namespace

Tensor lstm_sequence_forward(const Tensor& x, std::span<const LstmDirection> dirs, bool final_cell, LstmSaved& saved) {
  const Geometry g = geometry(x, dirs, final_cell);
  const Dtype dt = x.dtype();
  Tensor y = Tensor::empty({g.B, g.Tout, g.D * g.H}, dt);
  saved.gates = Tensor::empty({g.B, g.T, g.D * 4 * g.H}, dt);
  saved.cells = Tensor::empty({g.B, g.T, g.D * g.H}, dt);
  saved.tanh_cells = Tensor::empty({g.B, g.T, g.D * g.H}, dt);
  saved.hprev = Tensor::empty({g.B, g.T, g.D * g.H}, dt);
  dispatch(dt, [&](auto tag) {
    using T = decltype(tag);
    forward_impl<T>(g, x.data<T>(), dirs, final_cell, y.data<T>(), saved.gates.data<T>(), saved.cells.data<T>(),
                    saved.tanh_cells.data<T>(), saved.hprev.data<T>());
  });
  return y;
}

Tensor lstm_sequence_backward(const Tensor& dy, const Tensor& x, std::span<const LstmDirection> dirs, bool final_cell,
                              const LstmSaved& saved, bool want_x, std::span<LstmParts<Tensor>> grads,
                              std::span<const LstmParts<bool>> wanted, Tensor* pre_activation_grads) {
  const Geometry g = geometry(x, dirs, final_cell);
  if (!(dy.shape() == Shape{g.B, g.Tout, g.D * g.H}))
    fail("[lstm_fused] expected a gradient of shape [{}, {}, {}], got {}", g.B, g.Tout, g.D * g.H, dy.shape().str());
  if (grads.size() != dirs.size() || wanted.size() != dirs.size())
    fail("[lstm_fused] internal: {} directions, {} gradient slots", dirs.size(), grads.size());
  Tensor dx = want_x ? Tensor::empty(x.shape(), x.dtype()) : Tensor();
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    backward_impl<T>(g, dy.data<T>(), x.data<T>(), dirs, final_cell, saved, want_x ? dx.data<T>() : nullptr, grads, wanted,
                     pre_activation_grads);
  });
  return dx;
}

namespace {

Tensor value_or_none(const Var& v) { return v.defined() ? v.value() : Tensor(); }

// The tensors of a direction's parts (h0 and c0 may be undefined: zeros).
LstmDirection direction_of(const LstmParts<Var>& v, bool reverse) {
  LstmDirection d;
  for (std::size_t j = 0; j < LstmParts<Var>::count; ++j) d[j] = value_or_none(v[j]);
  d.reverse = reverse;
  return d;
}

// The first-order backward shared by the sequence and the cell node: inputs are x, then
// each direction's parts (lstm_input). `x_shape` is the shape the kernel saw
// ([B, T, in]); the returned dx takes the node input's own shape. With `defer_weights` (one
// direction: the one-step cell, whose weights recur at every step of the caller's loop) the
// weight gradients are left to the engine as factors where it takes them
// (GradContext::defer_outer): xᵀ·da and h_prevᵀ·da.
std::vector<Tensor> fused_backward(const GradContext& c, const LstmSaved& saved, const std::vector<bool>& reverse,
                                   bool final_cell, const Shape& x_shape, const Shape& y_shape, bool defer_weights) {
  const std::size_t D = reverse.size();
  std::vector<LstmDirection> dirs(D);
  std::vector<LstmParts<bool>> wanted(D);
  for (std::size_t d = 0; d < D; ++d) {
    LstmParts<Var> inputs;
    for (std::size_t j = 0; j < LstmParts<Var>::count; ++j) {
      inputs[j] = c.inputs[lstm_input(d, j)];
      wanted[d][j] = c.needs_grad(lstm_input(d, j));
    }
    dirs[d] = direction_of(inputs, reverse[d]);
  }
  const std::size_t w_ih = lstm_input(0, 0), w_hh = lstm_input(0, 1);
  const bool defer_ih = defer_weights && D == 1 && c.can_defer(w_ih), defer_hh = defer_weights && D == 1 && c.can_defer(w_hh);
  if (defer_ih) wanted[0].w_ih = false;
  if (defer_hh) wanted[0].w_hh = false;
  std::vector<LstmParts<Tensor>> grads(D);
  const Tensor& x = c.inputs[0].value();
  Tensor da;
  Tensor dx = lstm_sequence_backward(c.grad.value().reshape(y_shape), x.reshape(x_shape), dirs, final_cell, saved,
                                     c.needs_grad(0), grads, wanted, defer_ih || defer_hh ? &da : nullptr);
  if (defer_ih || defer_hh) {
    const std::int64_t rows = x_shape[0] * x_shape[1];
    const Tensor da_rows = da.reshape({rows, da.shape()[2]});
    if (defer_ih) c.defer_outer(w_ih, x.reshape({rows, x_shape[2]}), da_rows);
    if (defer_hh) c.defer_outer(w_hh, saved.hprev.reshape({rows, saved.hprev.shape()[2]}), da_rows);
  }
  std::vector<Tensor> out;
  out.reserve(lstm_input(D, 0));
  out.push_back(dx.defined() ? dx.reshape(x.shape()) : Tensor());
  for (const LstmParts<Tensor>& gd : grads)
    for (std::size_t j = 0; j < LstmParts<Tensor>::count; ++j) out.push_back(gd[j]);
  return out;
}

}  // namespace

Var lstm_fused(const Var& x, std::span<const LstmDirectionVars> dv, bool final_cell) {
  std::vector<LstmDirection> dirs;
  std::vector<Var> inputs{x};
  std::vector<bool> reverse;
  for (const LstmDirectionVars& d : dv) {
    dirs.push_back(direction_of(d, d.reverse));
    for (std::size_t j = 0; j < LstmParts<Var>::count; ++j) inputs.push_back(d[j]);
    reverse.push_back(d.reverse);
  }
  auto saved = std::make_shared<LstmSaved>();
  Tensor y = lstm_sequence_forward(x.value(), dirs, final_cell, *saved);
  Shape x_shape = x.shape(), y_shape = y.shape();
  return record_first_order("lstm_fused", std::move(y), std::move(inputs),
                            [saved, reverse, final_cell, x_shape, y_shape](const GradContext& c) {
                              return fused_backward(c, *saved, reverse, final_cell, x_shape, y_shape, false);
                            });
}

Var lstm_cell_fused(const Var& x, const Var& h, const Var& c, const Var& w_ih, const Var& w_hh, const Var& b_ih,
                    const Var& b_hh) {
  if (x.rank() != 2) fail("[lstm_cell_fused] expected x [B, in], got {}", x.shape().str());
  const std::int64_t B = x.size(0), H = w_hh.rank() == 2 ? w_hh.size(0) : 0;
  // One step of the sequence kernel: x as [B, 1, in], the new cell state in slot T = 1,
  // so that the output [B, 2, H] is [h' | c'] row by row, i.e. [B, 2H].
  const Shape x_shape{B, 1, x.size(1)}, y_shape{B, 2, H};
  const LstmParts<Var> parts{w_ih, w_hh, b_ih, b_hh, h, c};
  const LstmDirection dirs[1] = {direction_of(parts, false)};
  auto saved = std::make_shared<LstmSaved>();
  Tensor y = lstm_sequence_forward(x.value().reshape(x_shape), dirs, true, *saved).reshape({B, 2 * H});
  return record_first_order("lstm_cell_fused", std::move(y), {x, w_ih, w_hh, b_ih, b_hh, h, c},  // lstm_input's order
                            [saved, x_shape, y_shape](const GradContext& ctx) {
                              return fused_backward(ctx, *saved, {false}, true, x_shape, y_shape, true);
                            });
}

void lstm_gate_step(float* a, const float* bias, float* c, float* tanh_c, float* h, std::int64_t H) {
  // In place is right: each packet of c_{t−1} is read before the same packet of c_t is written.
  gate_row<float>(a, bias, c, c, tanh_c, h, nullptr, H, 0, H);
}

}  // namespace mograd
