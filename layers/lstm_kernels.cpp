// The fused LSTM kernels (the math and the layout are in lstm_kernels.h).
#include "layers/lstm_kernels.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>
#include <memory>

#include "autograd/record.h"
#include "tensor/eigen_map.h"
#include "tensor/error.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

template <class T> using Strided = Eigen::Map<RowMatrix<T>, 0, Eigen::OuterStride<>>;
template <class T> using ConstStrided = Eigen::Map<const RowMatrix<T>, 0, Eigen::OuterStride<>>;
using Stride = Eigen::OuterStride<>;
namespace ei = Eigen::internal;

// --- the per-step product -------------------------------------------------------------
// C[m, n] = (or +=) Σ_k A[m, k]·W[k, n], every row-major with its own leading dimension.
// Each element is one FMA chain over k from 0, added to C at the end, whichever tile, SIMD
// lane or scalar tail computes it: the bits do not depend on how M and N are split among
// threads (Eigen's GEMM gives no such promise: its results change with the block shape).
// W is read in place, unpacked: per step it is the same matrix, and at these sizes
// (B ≈ 32 rows) repacking it every step would cost as much as the product.
template <class T> inline T scalar_madd(T a, T b, T c) {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;  // what Eigen's pmadd does without FMA
#endif
}

template <class T, bool Acc, int R, int P>
inline void step_tile(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t K) {
  using Pk = typename ei::packet_traits<T>::type;
  constexpr int L = ei::packet_traits<T>::size;
  Pk acc[R][P];
  for (int r = 0; r < R; ++r)
    for (int p = 0; p < P; ++p) acc[r][p] = ei::pset1<Pk>(T(0));
  for (std::int64_t k = 0; k < K; ++k) {
    Pk w[P];
    for (int p = 0; p < P; ++p) w[p] = ei::ploadu<Pk>(W + k * ldw + p * L);
    for (int r = 0; r < R; ++r) {
      const Pk a = ei::pset1<Pk>(A[r * lda + k]);
      for (int p = 0; p < P; ++p) acc[r][p] = ei::pmadd(a, w[p], acc[r][p]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int p = 0; p < P; ++p) {
      T* c = C + r * ldc + p * L;
      ei::pstoreu(c, Acc ? ei::padd(ei::ploadu<Pk>(c), acc[r][p]) : acc[r][p]);
    }
}

template <class T, bool Acc, int P>
void step_rows(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t M,
               std::int64_t K) {
  constexpr int R = 6;  // 6 rows × 4 packets: 24 accumulators of the 32 vector registers
  std::int64_t m = 0;
  for (; m + R <= M; m += R) step_tile<T, Acc, R, P>(C + m * ldc, ldc, A + m * lda, lda, W, ldw, K);
  T* c = C + m * ldc;
  const T* a = A + m * lda;
  switch (M - m) {
    case 5: step_tile<T, Acc, 5, P>(c, ldc, a, lda, W, ldw, K); break;
    case 4: step_tile<T, Acc, 4, P>(c, ldc, a, lda, W, ldw, K); break;
    case 3: step_tile<T, Acc, 3, P>(c, ldc, a, lda, W, ldw, K); break;
    case 2: step_tile<T, Acc, 2, P>(c, ldc, a, lda, W, ldw, K); break;
    case 1: step_tile<T, Acc, 1, P>(c, ldc, a, lda, W, ldw, K); break;
    default: break;
  }
}

template <class T, bool Acc>
void step_gemm(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t M,
               std::int64_t K, std::int64_t N) {
  constexpr int L = ei::packet_traits<T>::size;
  std::int64_t j = 0;
  for (; j + 4 * L <= N; j += 4 * L) step_rows<T, Acc, 4>(C + j, ldc, A, lda, W + j, ldw, M, K);
  switch ((N - j) / L) {
    case 3: step_rows<T, Acc, 3>(C + j, ldc, A, lda, W + j, ldw, M, K); j += 3 * L; break;
    case 2: step_rows<T, Acc, 2>(C + j, ldc, A, lda, W + j, ldw, M, K); j += 2 * L; break;
    case 1: step_rows<T, Acc, 1>(C + j, ldc, A, lda, W + j, ldw, M, K); j += L; break;
    default: break;
  }
  for (; j < N; ++j)
    for (std::int64_t m = 0; m < M; ++m) {
      T acc = T(0);
      for (std::int64_t k = 0; k < K; ++k) acc = scalar_madd(A[m * lda + k], W[k * ldw + j], acc);
      C[m * ldc + j] = Acc ? C[m * ldc + j] + acc : acc;
    }
}

// --- the gate math ---------------------------------------------------------------------
// On explicit SIMD packets: Eigen's array .tanh() on these maps compiled to a scalar tanhf
// loop (a third of the layer's time). float uses Eigen's fast rational approximations
// (a few ulp); double, kept for the gradient checks, the libm functions lane by lane. A
// partial packet (a unit range not a multiple of the width) goes through the same packet
// code on a zero-padded copy, so an element's value never depends on where a range starts.
template <class T> struct Packets {
  using P = typename ei::packet_traits<T>::type;
  static constexpr int L = ei::packet_traits<T>::size;
  static P sigmoid(const P& x) {
    if constexpr (std::is_same_v<T, float>) {
      return ei::scalar_logistic_op<float>().packetOp(x);
    } else {
      return lanes(x, [](T v) { return T(1) / (T(1) + std::exp(-v)); });
    }
  }
  static P tanh(const P& x) {
    if constexpr (std::is_same_v<T, float>) {
      return ei::ptanh(x);
    } else {
      return lanes(x, [](T v) { return std::tanh(v); });
    }
  }
  template <class F> static P lanes(const P& x, F f) {
    alignas(64) T v[L];
    ei::pstore(v, x);
    for (int l = 0; l < L; ++l) v[l] = f(v[l]);
    return ei::pload<P>(v);
  }
  // The first m ≤ L elements at p (zeros after them).
  static P load(const T* p, std::int64_t m) {
    if (m == L) return ei::ploadu<P>(p);
    alignas(64) T v[L] = {};
    std::copy_n(p, m, v);
    return ei::pload<P>(v);
  }
  static void store(T* p, const P& x, std::int64_t m) {
    if (m == L) return ei::pstoreu(p, x);
    alignas(64) T v[L];
    ei::pstore(v, x);
    std::copy_n(v, m, p);
  }
};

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
    const P i = K::sigmoid(ei::padd(K::load(a + j, m), K::load(bias + j, m)));
    const P f = K::sigmoid(ei::padd(K::load(a + H + j, m), K::load(bias + H + j, m)));
    const P g = K::tanh(ei::padd(K::load(a + 2 * H + j, m), K::load(bias + 2 * H + j, m)));
    const P o = K::sigmoid(ei::padd(K::load(a + 3 * H + j, m), K::load(bias + 3 * H + j, m)));
    const P ig = ei::pmul(i, g);
    const P cn = cp ? ei::padd(ei::pmul(f, K::load(cp + j, m)), ig) : ig;
    const P tcn = K::tanh(cn);
    const P hn = ei::pmul(o, tcn);
    K::store(a + j, i, m);
    K::store(a + H + j, f, m);
    K::store(a + 2 * H + j, g, m);
    K::store(a + 3 * H + j, o, m);
    K::store(c + j, cn, m);
    K::store(tc + j, tcn, m);
    K::store(h + j, hn, m);
    if (h_next) K::store(h_next + j, hn, m);
  }
}

// --- the whole-sequence products --------------------------------------------------------
// Eigen's GEMM, cut into a number of pieces fixed by the problem's size (never by the
// thread count); the pieces run on the threads with Eigen single-threaded inside. Eigen's
// own threading would change its blocking, hence the bits, with the thread count.
// Below kPieceWork multiply-adds there is one piece, which Eigen never splits itself
// (it needs 2 × 50 000).
constexpr std::int64_t kPieceWork = 1 << 16;

template <class F> void in_pieces(std::int64_t work, F&& piece) {
  const int pieces = work >= kPieceWork ? 2 : 1;
  const int threads = omp_in_parallel() ? 1 : std::min(num_threads(), pieces);
  if (threads <= 1) {
    for (int p = 0; p < pieces; ++p) piece(p, pieces);
    return;
  }
#pragma omp parallel for num_threads(threads) schedule(static, 1)
  for (int p = 0; p < pieces; ++p) piece(p, pieces);
}

// [begin, end) of piece p of n items cut in `pieces`.
inline std::pair<std::int64_t, std::int64_t> piece_range(std::int64_t n, int p, int pieces) {
  return {n * p / pieces, n * (p + 1) / pieces};
}

// Below this many multiply-adds per step (B·H·4H per direction) the time loop stays on
// one thread: a barrier per step costs more than the split saves.
constexpr std::int64_t kParallelStepWork = 1 << 16;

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
  std::int64_t bound(int r) const {
    if (r >= per_dir) return H;
    std::int64_t u = H * r / per_dir;
    return H >= 32 * per_dir ? u / 16 * 16 : u;  // whole SIMD registers where H allows
  }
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
  if (g.H < 2 * p.per_dir) p.per_dir = 1;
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
  // The input projection of every step, per direction: one GEMM into the gate buffer
  // (in row pieces).
  for (std::int64_t d = 0; d < g.D; ++d) {
    ConstMatrixMap<T> W(dirs[d].w_ih.data<T>(), g.In, G4);
    in_pieces(BT * g.In * G4, [&](int p, int pieces) {
      auto [r0, r1] = piece_range(BT, p, pieces);
      Strided<T> A(gates + r0 * g.D * G4 + d * G4, r1 - r0, G4, Stride(g.D * G4));
      A.noalias() = ConstMatrixMap<T>(x + r0 * g.In, r1 - r0, g.In) * W;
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
        step_gemm<T, true>(a, g.gate_stride(), hp, g.state_stride(), w, G4, B, H, G4);
      } else {
        for (std::int64_t q = 0; q < 4; ++q)
          step_gemm<T, true>(a + q * H + u0, g.gate_stride(), hp, g.state_stride(), w + q * H + u0, G4, B, H, n);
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
                   const LstmSaved& saved, T* dx, std::span<LstmDirectionGrads> grads,
                   std::span<const std::array<bool, 6>> wanted) {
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
  const std::int64_t run_stride = g.D * H;
  // W_hhᵀ [4H, H] per direction, so that da·W_hhᵀ is the same row-major product as forward's.
  std::vector<Tensor> w_hh_t(static_cast<std::size_t>(g.D));
  for (std::int64_t d = 0; d < g.D; ++d) {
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
    if (!last)
      step_gemm<T, false>(dh_run + d * H + u0, run_stride, da + g.gate_at(0, t_next, d), g.gate_stride(),
                          w_hh_t[d].data<T>() + u0, H, B, G4, n);
    T* dbias = db + d * G4;
    for (std::int64_t b = 0; b < B; ++b) {
      const T* a = gates + g.gate_at(b, t, d);
      ConstSegment<T> i(a + u0, n), f(a + H + u0, n), gg(a + 2 * H + u0, n), o(a + 3 * H + u0, n);
      ConstSegment<T> tc(tanh_cells + g.state_at(b, t, d) + u0, n);
      Segment<T> dh(dh_run + b * run_stride + d * H + u0, n), dc(dc_run + b * run_stride + d * H + u0, n);
      ConstSegment<T> dy_h(dy + g.out_at(b, t, d) + u0, n);
      if (last) dh = dy_h;
      else dh += dy_h;
      if (!last) dc += dh * o * (T(1) - tc.square());
      else if (final_cell) dc = ConstSegment<T>(dy + g.out_at(b, g.T, d) + u0, n) + dh * o * (T(1) - tc.square());
      else dc = dh * o * (T(1) - tc.square());
      T* r = da + g.gate_at(b, t, d);
      Segment<T> di(r + u0, n), df(r + H + u0, n), dg(r + 2 * H + u0, n), dout(r + 3 * H + u0, n);
      di = dc * gg * i * (T(1) - i);
      dg = dc * i * (T(1) - gg.square());
      dout = dh * tc * o * (T(1) - o);
      const T* cp = s > 0 ? cells + g.state_at(b, t_prev, d) : (dir.c0.defined() ? dir.c0.data<T>() + b * H : nullptr);
      if (cp) df = dc * ConstSegment<T>(cp + u0, n) * f * (T(1) - f);
      else df.setZero();
      dc *= f;  // dc_{t−1}
      for (std::int64_t q = 0; q < 4; ++q) Segment<T>(dbias + q * H + u0, n) += ConstSegment<T>(r + q * H + u0, n);
    }
  });

  // The weight and input gradients: one GEMM each over all steps.
  ConstMatrixMap<T> X(x, BT, g.In);
  for (std::int64_t d = 0; d < g.D; ++d) {
    const std::array<bool, 6>& want = wanted[d];
    LstmDirectionGrads& out = grads[d];
    const LstmDirection& dir = dirs[d];
    ConstStrided<T> A(da + d * G4, BT, G4, Stride(g.D * G4));
    if (want[0]) {
      out.w_ih = Tensor::empty({g.In, G4}, dt);
      MatrixMap<T> W = as_matrix<T>(out.w_ih, g.In, G4);
      in_pieces(BT * g.In * G4, [&](int p, int pieces) {
        auto [c0, c1] = piece_range(G4, p, pieces);
        W.middleCols(c0, c1 - c0).noalias() = X.transpose() * A.middleCols(c0, c1 - c0);
      });
    }
    if (want[1]) {
      out.w_hh = Tensor::empty({H, G4}, dt);
      MatrixMap<T> W = as_matrix<T>(out.w_hh, H, G4);
      ConstStrided<T> Hp(hprev + d * H, BT, H, Stride(g.D * H));
      in_pieces(BT * H * G4, [&](int p, int pieces) {
        auto [c0, c1] = piece_range(G4, p, pieces);
        W.middleCols(c0, c1 - c0).noalias() = Hp.transpose() * A.middleCols(c0, c1 - c0);
      });
    }
    if (want[2] || want[3]) {
      Tensor bias_grad = db_t.narrow_rows(d * G4, (d + 1) * G4);
      if (want[2] && want[3]) {
        out.b_ih = bias_grad;
        out.b_hh = bias_grad.clone();  // two leaves, two buffers: an in-place update of one must not touch the other
      } else if (want[2]) {
        out.b_ih = bias_grad;
      } else {
        out.b_hh = bias_grad;
      }
    }
    if (want[4]) {
      const std::int64_t t0 = time_of(g, dir.reverse, 0);
      out.h0 = Tensor::empty({B, H}, dt);
      step_gemm<T, false>(out.h0.data<T>(), H, da + g.gate_at(0, t0, d), g.gate_stride(), w_hh_t[d].data<T>(), H, B, G4, H);
    }
    if (want[5]) {
      out.c0 = Tensor::empty({B, H}, dt);
      T* c0 = out.c0.data<T>();
      for (std::int64_t b = 0; b < B; ++b) std::copy_n(dc_run + b * run_stride + d * H, H, c0 + b * H);
    }
  }
  if (dx) {
    in_pieces(BT * g.D * G4 * g.In, [&](int p, int pieces) {
      auto [r0, r1] = piece_range(BT, p, pieces);
      MatrixMap<T> DX(dx + r0 * g.In, r1 - r0, g.In);
      for (std::int64_t d = 0; d < g.D; ++d) {
        ConstStrided<T> A(da + r0 * g.D * G4 + d * G4, r1 - r0, G4, Stride(g.D * G4));
        auto W = ConstMatrixMap<T>(dirs[d].w_ih.data<T>(), g.In, G4).transpose();
        if (d == 0) DX.noalias() = A * W;
        else DX.noalias() += A * W;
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
                              const LstmSaved& saved, bool want_x, std::span<LstmDirectionGrads> grads,
                              std::span<const std::array<bool, 6>> wanted) {
  const Geometry g = geometry(x, dirs, final_cell);
  if (!(dy.shape() == Shape{g.B, g.Tout, g.D * g.H}))
    fail("[lstm_fused] expected a gradient of shape [{}, {}, {}], got {}", g.B, g.Tout, g.D * g.H, dy.shape().str());
  if (grads.size() != dirs.size() || wanted.size() != dirs.size())
    fail("[lstm_fused] internal: {} directions, {} gradient slots", dirs.size(), grads.size());
  Tensor dx = want_x ? Tensor::empty(x.shape(), x.dtype()) : Tensor();
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    backward_impl<T>(g, dy.data<T>(), x.data<T>(), dirs, final_cell, saved, want_x ? dx.data<T>() : nullptr, grads, wanted);
  });
  return dx;
}

namespace {

// The first-order backward shared by the sequence and the cell node: inputs are x, then
// per direction w_ih, w_hh, b_ih, b_hh, h0, c0. `x_shape` is the shape the kernel saw
// ([B, T, in]); the returned dx takes the node input's own shape.
std::vector<Tensor> fused_backward(const GradContext& c, const LstmSaved& saved, const std::vector<bool>& reverse,
                                   bool final_cell, const Shape& x_shape, const Shape& y_shape) {
  const std::size_t D = reverse.size();
  std::vector<LstmDirection> dirs(D);
  std::vector<std::array<bool, 6>> wanted(D);
  for (std::size_t d = 0; d < D; ++d) {
    const Var* v = &c.inputs[1 + 6 * d];
    dirs[d] = {v[0].value(), v[1].value(), v[2].value(), v[3].value(), v[4].defined() ? v[4].value() : Tensor(),
               v[5].defined() ? v[5].value() : Tensor(), reverse[d]};
    for (std::size_t j = 0; j < 6; ++j) wanted[d][j] = c.needs_grad(1 + 6 * d + j);
  }
  std::vector<LstmDirectionGrads> grads(D);
  const Tensor& x = c.inputs[0].value();
  Tensor dx = lstm_sequence_backward(c.grad.value().reshape(y_shape), x.reshape(x_shape), dirs, final_cell, saved,
                                     c.needs_grad(0), grads, wanted);
  std::vector<Tensor> out;
  out.reserve(1 + 6 * D);
  out.push_back(dx.defined() ? dx.reshape(x.shape()) : Tensor());
  for (const LstmDirectionGrads& gd : grads)
    for (const Tensor* t : {&gd.w_ih, &gd.w_hh, &gd.b_ih, &gd.b_hh, &gd.h0, &gd.c0}) out.push_back(*t);
  return out;
}

Tensor value_or_none(const Var& v) { return v.defined() ? v.value() : Tensor(); }

}  // namespace

Var lstm_fused(const Var& x, std::span<const LstmDirectionVars> dv, bool final_cell) {
  std::vector<LstmDirection> dirs;
  std::vector<Var> inputs{x};
  std::vector<bool> reverse;
  for (const LstmDirectionVars& d : dv) {
    dirs.push_back({d.w_ih.value(), d.w_hh.value(), d.b_ih.value(), d.b_hh.value(), value_or_none(d.h0), value_or_none(d.c0),
                    d.reverse});
    inputs.insert(inputs.end(), {d.w_ih, d.w_hh, d.b_ih, d.b_hh, d.h0, d.c0});
    reverse.push_back(d.reverse);
  }
  auto saved = std::make_shared<LstmSaved>();
  Tensor y = lstm_sequence_forward(x.value(), dirs, final_cell, *saved);
  Shape x_shape = x.shape(), y_shape = y.shape();
  return record_first_order("lstm_fused", std::move(y), std::move(inputs),
                            [saved, reverse, final_cell, x_shape, y_shape](const GradContext& c) {
                              return fused_backward(c, *saved, reverse, final_cell, x_shape, y_shape);
                            });
}

Var lstm_cell_fused(const Var& x, const Var& h, const Var& c, const Var& w_ih, const Var& w_hh, const Var& b_ih,
                    const Var& b_hh) {
  if (x.rank() != 2) fail("[lstm_cell_fused] expected x [B, in], got {}", x.shape().str());
  const std::int64_t B = x.size(0), H = w_hh.rank() == 2 ? w_hh.size(0) : 0;
  // One step of the sequence kernel: x as [B, 1, in], the new cell state in slot T = 1,
  // so that the output [B, 2, H] is [h' | c'] row by row, i.e. [B, 2H].
  const Shape x_shape{B, 1, x.size(1)}, y_shape{B, 2, H};
  const LstmDirection dirs[1] = {{w_ih.value(), w_hh.value(), b_ih.value(), b_hh.value(), value_or_none(h), value_or_none(c), false}};
  auto saved = std::make_shared<LstmSaved>();
  Tensor y = lstm_sequence_forward(x.value().reshape(x_shape), dirs, true, *saved).reshape({B, 2 * H});
  return record_first_order("lstm_cell_fused", std::move(y), {x, w_ih, w_hh, b_ih, b_hh, h, c},
                            [saved, x_shape, y_shape](const GradContext& ctx) {
                              return fused_backward(ctx, *saved, {false}, true, x_shape, y_shape);
                            });
}

}  // namespace mograd
