// The fused LSTM kernels (the math and the layout are in lstm_kernels.h).
#include "layers/lstm_kernels.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <type_traits>

#include "autograd/record.h"
#include "tensor/eigen_map.h"
#include "tensor/error.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

namespace ei = Eigen::internal;

// --- SIMD packets ------------------------------------------------------------------------
// The gate math runs on explicit packets: Eigen's array .tanh() on these maps compiled to a
// scalar tanhf loop (a third of the layer's time). float uses Eigen's fast rational
// approximations (a few ulp); double, kept for the gradient checks, the libm functions lane
// by lane. A partial packet (a unit range not a multiple of the width) goes through the same
// packet code on a zero-padded copy, so an element's value never depends on where a range
// starts.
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

// --- the products ------------------------------------------------------------------------
// Every product of the layer (the input projection of all steps, h·W_hh per step, da·W_hhᵀ
// per step, dx and the weight gradients over all steps) is made by one of three small
// kernels here rather than Eigen's GEMM:
//   step_gemm  C = (or +=) A·W, all row-major with their own leading dimensions: tiles of
//              6 rows × 4 SIMD packets of columns in 24 registers, A broadcast, W read in
//              place (no packing: per step it is the same matrix, and at B ≈ 32 rows
//              repacking it every step would cost as much as the product), no zero-fill.
//   dot_gemm   C = (or +=) A·Wᵀ with W row-major, for the few-row products of the one-step cell.
//   gemm_at_w  C = Aᵀ·W over B·T rows, for the weight gradients.
// Each element is computed the same way (an FMA chain, or a SIMD dot product reduced in a
// fixed order) whichever tile, lane or tail computes it, so the bits do not depend on how M
// and N are split among threads. Eigen's GEMM makes no such promise (its results change with
// the block shape and, through its blocking, with the thread count), and its packing and
// zero-fill cost more than they save at these shapes: these kernels ran the benchmark layer
// ~10 % faster than Eigen's GEMM did.

// Below this many multiply-adds a product stays on one thread.
constexpr std::int64_t kPieceWork = 1 << 16;

template <class T> inline T scalar_madd(T a, T b, T c) {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;  // what Eigen's pmadd does without FMA
#endif
}

// With TransA, A is read transposed: A(m, k) = A[k·lda + m] (the weight gradients read
// h_prevᵀ and xᵀ that way, with no transposed copy).
template <class T, bool Acc, bool TransA, int R, int P>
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
      const Pk a = ei::pset1<Pk>(TransA ? A[k * lda + r] : A[r * lda + k]);
      for (int p = 0; p < P; ++p) acc[r][p] = ei::pmadd(a, w[p], acc[r][p]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int p = 0; p < P; ++p) {
      T* c = C + r * ldc + p * L;
      ei::pstoreu(c, Acc ? ei::padd(ei::ploadu<Pk>(c), acc[r][p]) : acc[r][p]);
    }
}

template <class T, bool Acc, bool TransA, int P>
void step_rows(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t M,
               std::int64_t K) {
  constexpr int R = 6;  // 6 rows × 4 packets: 24 accumulators of the 32 vector registers
  auto row = [&](std::int64_t m) { return TransA ? A + m : A + m * lda; };
  std::int64_t m = 0;
  for (; m + R <= M; m += R) step_tile<T, Acc, TransA, R, P>(C + m * ldc, ldc, row(m), lda, W, ldw, K);
  T* c = C + m * ldc;
  const T* a = row(m);
  switch (M - m) {
    case 5: step_tile<T, Acc, TransA, 5, P>(c, ldc, a, lda, W, ldw, K); break;
    case 4: step_tile<T, Acc, TransA, 4, P>(c, ldc, a, lda, W, ldw, K); break;
    case 3: step_tile<T, Acc, TransA, 3, P>(c, ldc, a, lda, W, ldw, K); break;
    case 2: step_tile<T, Acc, TransA, 2, P>(c, ldc, a, lda, W, ldw, K); break;
    case 1: step_tile<T, Acc, TransA, 1, P>(c, ldc, a, lda, W, ldw, K); break;
    default: break;
  }
}

template <class T, bool Acc, bool TransA = false>
void step_gemm(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t M,
               std::int64_t K, std::int64_t N) {
  constexpr int L = ei::packet_traits<T>::size;
  std::int64_t j = 0;
  // One row (the streamed frame, batch 1) is a pass over W, bound by memory: 16 packets of a
  // W row per step of k read 1 KB contiguously where 4 read 256 B every 2 KB (measured:
  // 23.3 -> 22.5 µs a streamed frame of the 3-layer cleaner). Same FMA chain per element.
  if (M == 1)
    for (; j + 16 * L <= N; j += 16 * L) step_tile<T, Acc, TransA, 1, 16>(C + j, ldc, A, lda, W + j, ldw, K);
  for (; j + 4 * L <= N; j += 4 * L) step_rows<T, Acc, TransA, 4>(C + j, ldc, A, lda, W + j, ldw, M, K);
  switch ((N - j) / L) {
    case 3: step_rows<T, Acc, TransA, 3>(C + j, ldc, A, lda, W + j, ldw, M, K); j += 3 * L; break;
    case 2: step_rows<T, Acc, TransA, 2>(C + j, ldc, A, lda, W + j, ldw, M, K); j += 2 * L; break;
    case 1: step_rows<T, Acc, TransA, 1>(C + j, ldc, A, lda, W + j, ldw, M, K); j += L; break;
    default: break;
  }
  for (; j < N; ++j)
    for (std::int64_t m = 0; m < M; ++m) {
      T acc = T(0);
      for (std::int64_t k = 0; k < K; ++k)
        acc = scalar_madd(TransA ? A[k * lda + m] : A[m * lda + k], W[k * ldw + j], acc);
      C[m * ldc + j] = Acc ? C[m * ldc + j] + acc : acc;
    }
}

// C[m, n] = (or +=) Σ_k A[m, k]·W[n, k]: a product with Wᵀ, W row-major [N, K], read in place
// (backward's da·W_hhᵀ and da·W_ihᵀ, without transposed copies of the weights). Tiles of
// 4 rows × 4 columns, each element a SIMD dot product over k (zero-padded at the end of a
// row) reduced across lanes in a fixed order: again the same bits however M and N are split.
template <class T, bool Acc, int R, int NC>
inline void dot_tile(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t K) {
  using K_ = Packets<T>;
  using Pk = typename K_::P;
  constexpr int L = K_::L;
  Pk acc[R][NC];
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < NC; ++c) acc[r][c] = ei::pset1<Pk>(T(0));
  // Whole packets first, the zero-padded tail once after: with the tail's branch inside
  // the loop the compiler kept the accumulators on the stack (measured: 3× slower).
  std::int64_t k = 0;
  for (; k + L <= K; k += L) {
    Pk w[NC];
    for (int c = 0; c < NC; ++c) w[c] = ei::ploadu<Pk>(W + c * ldw + k);
    for (int r = 0; r < R; ++r) {
      const Pk a = ei::ploadu<Pk>(A + r * lda + k);
      for (int c = 0; c < NC; ++c) acc[r][c] = ei::pmadd(a, w[c], acc[r][c]);
    }
  }
  if (k < K) {
    Pk w[NC];
    for (int c = 0; c < NC; ++c) w[c] = K_::load(W + c * ldw + k, K - k);
    for (int r = 0; r < R; ++r) {
      const Pk a = K_::load(A + r * lda + k, K - k);
      for (int c = 0; c < NC; ++c) acc[r][c] = ei::pmadd(a, w[c], acc[r][c]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < NC; ++c) {
      const T v = ei::predux(acc[r][c]);
      C[r * ldc + c] = Acc ? C[r * ldc + c] + v : v;
    }
}

template <class T, bool Acc, int R>
void dot_cols(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t K,
              std::int64_t N) {
  constexpr int NC = 4;
  std::int64_t n = 0;
  for (; n + NC <= N; n += NC) dot_tile<T, Acc, R, NC>(C + n, ldc, A, lda, W + n * ldw, ldw, K);
  for (; n < N; ++n) dot_tile<T, Acc, R, 1>(C + n, ldc, A, lda, W + n * ldw, ldw, K);
}

template <class T, bool Acc>
void dot_gemm(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t M,
              std::int64_t K, std::int64_t N) {
  constexpr int R = 4;
  std::int64_t m = 0;
  for (; m + R <= M; m += R) dot_cols<T, Acc, R>(C + m * ldc, ldc, A + m * lda, lda, W, ldw, K, N);
  for (; m < M; ++m) dot_cols<T, Acc, 1>(C + m * ldc, ldc, A + m * lda, lda, W, ldw, K, N);
}

// C[M, N] = Aᵀ·W for A [K, M] and W [K, N] (row-major, leading dimensions lda, ldw), as the
// weight gradients need it (K = B·T rows). K is cut into fixed chunks so that a chunk of W
// stays in L1 while every row tile reads it (a chunk's sum is added to C: the bits depend
// on the chunk size, a constant, not on the threads); the columns are split over threads.
template <class T>
void gemm_at_w(T* C, std::int64_t ldc, const T* A, std::int64_t lda, const T* W, std::int64_t ldw, std::int64_t M,
               std::int64_t K, std::int64_t N) {
  constexpr std::int64_t KC = 128, L = ei::packet_traits<T>::size;
  const std::int64_t packets = (N + L - 1) / L;
  parallel_for(packets, std::max<std::int64_t>(1, kPieceWork / std::max<std::int64_t>(M * K * L, 1)),
               [&](std::int64_t p0, std::int64_t p1) {
                 const std::int64_t c0 = p0 * L, c1 = std::min(N, p1 * L);
                 for (std::int64_t k0 = 0; k0 < K; k0 += KC) {
                   const std::int64_t kn = std::min(KC, K - k0);
                   if (k0 == 0) step_gemm<T, false, true>(C + c0, ldc, A, lda, W + c0, ldw, M, kn, c1 - c0);
                   else step_gemm<T, true, true>(C + c0, ldc, A + k0 * lda, lda, W + k0 * ldw + c0, ldw, M, kn, c1 - c0);
                 }
               });
}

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
    const P i = K::load(a + j, m), f = K::load(a + H + j, m), g = K::load(a + 2 * H + j, m), o = K::load(a + 3 * H + j, m);
    const P t = K::load(tc + j, m);
    P dh = K::load(dy_h + j, m);
    if (!last) dh = ei::padd(K::load(dh_rec + j, m), dh);
    P dcv = ei::pmul(ei::pmul(dh, o), ei::psub(one, ei::pmul(t, t)));
    if (!last) dcv = ei::padd(K::load(dc + j, m), dcv);
    else if (dy_c) dcv = ei::padd(K::load(dy_c + j, m), dcv);
    const P di = ei::pmul(ei::pmul(ei::pmul(dcv, g), i), ei::psub(one, i));
    const P df = cp ? ei::pmul(ei::pmul(ei::pmul(dcv, K::load(cp + j, m)), f), ei::psub(one, f)) : ei::pset1<P>(T(0));
    const P dg = ei::pmul(ei::pmul(dcv, i), ei::psub(one, ei::pmul(g, g)));
    const P dout = ei::pmul(ei::pmul(ei::pmul(dh, t), o), ei::psub(one, o));
    K::store(dc + j, ei::pmul(dcv, f), m);
    const P grads[4] = {di, df, dg, dout};
    for (int q = 0; q < 4; ++q) {
      K::store(da + q * H + j, grads[q], m);
      K::store(db + q * H + j, ei::padd(K::load(db + q * H + j, m), grads[q]), m);
    }
  }
}

// body(r0, r1) over row ranges of [0, rows) split over the threads, for products made with
// step_gemm (whose bits do not depend on the split); `per_row` is the work of one row.
template <class F> void parallel_rows(std::int64_t rows, std::int64_t per_row, F&& body) {
  parallel_for(rows, std::max<std::int64_t>(1, kPieceWork / std::max<std::int64_t>(per_row, 1)), body);
}

// Below this many multiply-adds per step (B·H·4H per direction) the time loop stays on
// one thread: a barrier per step costs more than the split saves. At 1 << 16 a streamed
// frame (batch 1, H 128: exactly 1 << 16) went parallel and took 18.6 µs on 2 threads
// against 10.7 µs on one (`mograd bench stream`); batches of 4 and more still split.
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
      step_gemm<T, false>(gates + r0 * g.D * G4 + d * G4, g.D * G4, x + r0 * g.In, g.In, w, G4, r1 - r0, g.In, G4);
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
                   std::span<const std::array<bool, 6>> wanted, Tensor* da_out) {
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
  // Products with W_hhᵀ and W_ihᵀ: with few rows (the one-step cell), dot_gemm on W in place;
  // with many, transposed copies W_hhᵀ [4H, H], W_ihᵀ [4H, in] made once and the faster
  // step_gemm (the copies cost about what 64 rows of products save). Chosen by size alone,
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
        dot_gemm<T, false>(dh_run + d * H + u0, run_stride, da + g.gate_at(0, t_next, d), g.gate_stride(),
                           dir.w_hh.data<T>() + u0 * G4, G4, B, G4, n);
      else
        step_gemm<T, false>(dh_run + d * H + u0, run_stride, da + g.gate_at(0, t_next, d), g.gate_stride(),
                            w_hh_t[d].data<T>() + u0, H, B, G4, n);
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
    const std::array<bool, 6>& want = wanted[d];
    LstmDirectionGrads& out = grads[d];
    const LstmDirection& dir = dirs[d];
    if (want[0]) {
      out.w_ih = Tensor::empty({g.In, G4}, dt);
      gemm_at_w<T>(out.w_ih.data<T>(), G4, x, g.In, da + d * G4, g.D * G4, g.In, BT, G4);
    }
    if (want[1]) {
      out.w_hh = Tensor::empty({H, G4}, dt);
      gemm_at_w<T>(out.w_hh.data<T>(), G4, hprev + d * H, g.D * H, da + d * G4, g.D * G4, H, BT, G4);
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
      const T* a0 = da + g.gate_at(0, t0, d);
      if (use_dot) dot_gemm<T, false>(out.h0.data<T>(), H, a0, g.gate_stride(), dir.w_hh.data<T>(), G4, B, G4, H);
      else step_gemm<T, false>(out.h0.data<T>(), H, a0, g.gate_stride(), w_hh_t[d].data<T>(), H, B, G4, H);
    }
    if (want[5]) {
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
        if (d == 0) dot_gemm<T, false>(dx + r0 * g.In, g.In, a, g.D * G4, dirs[d].w_ih.data<T>(), G4, r1 - r0, G4, g.In);
        else dot_gemm<T, true>(dx + r0 * g.In, g.In, a, g.D * G4, dirs[d].w_ih.data<T>(), G4, r1 - r0, G4, g.In);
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
        if (d == 0) step_gemm<T, false>(dx + r0 * g.In, g.In, a, g.D * G4, w_ih_t[d].data<T>(), g.In, r1 - r0, G4, g.In);
        else step_gemm<T, true>(dx + r0 * g.In, g.In, a, g.D * G4, w_ih_t[d].data<T>(), g.In, r1 - r0, G4, g.In);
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
                              std::span<const std::array<bool, 6>> wanted, Tensor* pre_activation_grads) {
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

// The first-order backward shared by the sequence and the cell node: inputs are x, then
// per direction w_ih, w_hh, b_ih, b_hh, h0, c0. `x_shape` is the shape the kernel saw
// ([B, T, in]); the returned dx takes the node input's own shape. With `defer_weights` (one
// direction: the one-step cell, whose weights recur at every step of the caller's loop) the
// weight gradients are left to the engine as factors where it takes them
// (GradContext::defer_outer): xᵀ·da and h_prevᵀ·da.
std::vector<Tensor> fused_backward(const GradContext& c, const LstmSaved& saved, const std::vector<bool>& reverse,
                                   bool final_cell, const Shape& x_shape, const Shape& y_shape, bool defer_weights) {
  const std::size_t D = reverse.size();
  std::vector<LstmDirection> dirs(D);
  std::vector<std::array<bool, 6>> wanted(D);
  for (std::size_t d = 0; d < D; ++d) {
    const Var* v = &c.inputs[1 + 6 * d];
    dirs[d] = {v[0].value(), v[1].value(), v[2].value(), v[3].value(), v[4].defined() ? v[4].value() : Tensor(),
               v[5].defined() ? v[5].value() : Tensor(), reverse[d]};
    for (std::size_t j = 0; j < 6; ++j) wanted[d][j] = c.needs_grad(1 + 6 * d + j);
  }
  const bool defer_ih = defer_weights && D == 1 && c.can_defer(1), defer_hh = defer_weights && D == 1 && c.can_defer(2);
  if (defer_ih) wanted[0][0] = false;
  if (defer_hh) wanted[0][1] = false;
  std::vector<LstmDirectionGrads> grads(D);
  const Tensor& x = c.inputs[0].value();
  Tensor da;
  Tensor dx = lstm_sequence_backward(c.grad.value().reshape(y_shape), x.reshape(x_shape), dirs, final_cell, saved,
                                     c.needs_grad(0), grads, wanted, defer_ih || defer_hh ? &da : nullptr);
  if (defer_ih || defer_hh) {
    const std::int64_t rows = x_shape[0] * x_shape[1];
    const Tensor da_rows = da.reshape({rows, da.shape()[2]});
    if (defer_ih) c.defer_outer(1, x.reshape({rows, x_shape[2]}), da_rows);
    if (defer_hh) c.defer_outer(2, saved.hprev.reshape({rows, saved.hprev.shape()[2]}), da_rows);
  }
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
  const LstmDirection dirs[1] = {
      {w_ih.value(), w_hh.value(), b_ih.value(), b_hh.value(), value_or_none(h), value_or_none(c), false}};
  auto saved = std::make_shared<LstmSaved>();
  Tensor y = lstm_sequence_forward(x.value().reshape(x_shape), dirs, true, *saved).reshape({B, 2 * H});
  return record_first_order("lstm_cell_fused", std::move(y), {x, w_ih, w_hh, b_ih, b_hh, h, c},
                            [saved, x_shape, y_shape](const GradContext& ctx) {
                              return fused_backward(ctx, *saved, {false}, true, x_shape, y_shape, true);
                            });
}

void lstm_gate_step(float* a, const float* bias, float* c, float* tanh_c, float* h, std::int64_t H) {
  // In place is right: each packet of c_{t−1} is read before the same packet of c_t is written.
  gate_row<float>(a, bias, c, c, tanh_c, h, nullptr, H, 0, H);
}

}  // namespace mograd
