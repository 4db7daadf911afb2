// conv1d forward + backward (dx, dw, db) through the autograd graph, against a plain
// im2col + Eigen GEMM implementation with preallocated buffers.
//
// Shape: 32 sequences of 200 frames, 64 channels in and out, kernel 3, padding 1, in
// mograd's channels-last layout: x [B, T, Cin], w [K, Cin, Cout], bias [Cout]
// (PyTorch's input [32, 64, 200]). With channels last, the im2col row of output frame t is
// the K·Cin values x[t−1 .. t+1, :], so the whole convolution is GEMMs:
//   forward      y    = cols · W               cols [B·T, K·Cin], W [K·Cin, Cout]
//   grad input   dx   = col2im(gy · Wᵀ)
//   grad weight  dW   = colsᵀ · gy
//   grad bias    db   = column sums of gy
#include <omp.h>

#include <Eigen/Core>
#include <cstring>
#include <fmt/format.h>

#include "autograd/engine.h"
#include "autograd/ops.h"
#include "bench/bench.h"
#include "tensor/random.h"

namespace bench {
namespace {

constexpr std::int64_t kBatch = 32, kFrames = 200, kCin = 64, kCout = 64, kKernel = 3, kPad = 1;
constexpr std::int64_t kRows = kBatch * kFrames, kWindow = kKernel * kCin;
constexpr double kForwardFlops = 2.0 * kRows * kWindow * kCout;
const mograd::Conv1dGeometry kGeometry{.stride = 1, .padding = kPad, .dilation = 1};

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstMap = Eigen::Map<const RowMajor>;

// Built once and shared by both variants: x, w, bias and the upstream gradient gy.
struct Inputs {
  mograd::Tensor x, w, bias, gy;
};
const Inputs& inputs() {
  static Inputs in = [] {
    mograd::Generator gen(3);
    return Inputs{mograd::rand_uniform({kBatch, kFrames, kCin}, -1.0, 1.0, gen),
                  mograd::rand_uniform({kKernel, kCin, kCout}, -0.1, 0.1, gen),
                  mograd::rand_uniform({kCout}, -0.1, 0.1, gen),
                  mograd::rand_uniform({kBatch, kFrames, kCout}, -1.0, 1.0, gen)};
  }();
  return in;
}

// The reference. Eigen threads the GEMMs; the copies are split over threads with OpenMP
// so that the 2-thread reference is not held back by single-threaded im2col.
struct Reference {
  RowMajor cols, y, dcols, dx, dw;
  Eigen::RowVectorXf db;
  Reference() : cols(kRows, kWindow), y(kRows, kCout), dcols(kRows, kWindow), dx(kRows, kCin), dw(kWindow, kCout), db(kCout) {}

  void step(const Inputs& in, int threads) {
    const float* x = in.x.data<float>();
    ConstMap W(in.w.data<float>(), kWindow, kCout), gy(in.gy.data<float>(), kRows, kCout);
#pragma omp parallel for num_threads(threads)
    for (std::int64_t r = 0; r < kRows; ++r) {  // im2col, zeros where the window hangs over an end
      std::int64_t b = r / kFrames, t = r % kFrames;
      for (std::int64_t k = 0; k < kKernel; ++k) {
        std::int64_t s = t + k - kPad;
        float* dst = cols.data() + r * kWindow + k * kCin;
        if (s >= 0 && s < kFrames) std::memcpy(dst, x + (b * kFrames + s) * kCin, kCin * sizeof(float));
        else std::memset(dst, 0, kCin * sizeof(float));
      }
    }
    y.noalias() = cols * W;
    y.rowwise() += Eigen::Map<const Eigen::RowVectorXf>(in.bias.data<float>(), kCout);

    dcols.noalias() = gy * W.transpose();
#pragma omp parallel for num_threads(threads)
    for (std::int64_t b = 0; b < kBatch; ++b) {  // col2im: sequences do not overlap
      dx.middleRows(b * kFrames, kFrames).setZero();
      for (std::int64_t t = 0; t < kFrames; ++t)
        for (std::int64_t k = 0; k < kKernel; ++k) {
          std::int64_t s = t + k - kPad;
          if (s >= 0 && s < kFrames) dx.row(b * kFrames + s) += dcols.row(b * kFrames + t).segment(k * kCin, kCin);
        }
    }
    dw.noalias() = cols.transpose() * gy;
    db = gy.colwise().sum();
  }
};

// One mograd step: a fresh graph through conv1d and back to all three leaves.
struct Leaves {
  mograd::Var x, w, bias, gy;
  explicit Leaves(const Inputs& in) : x(in.x, true), w(in.w, true), bias(in.bias, true), gy(in.gy) {}

  mograd::Var step() {
    for (mograd::Var* v : {&x, &w, &bias}) v->zero_grad();  // no accumulation into last step's
    mograd::Var y = mograd::conv1d(x, w, bias, kGeometry);
    mograd::backward(y, gy);
    return y;
  }
};

template <class Body> void run(benchmark::State& state, Body body) {
  const int threads = use_threads(state);
  const std::string key = fmt::format("conv1d/threads:{}", threads);
  const Inputs& in = inputs();
  Reference ref;
  Leaves leaves(in);
  validate_once(key, [&] {
    ref.step(in, threads);
    mograd::Var y = leaves.step();
    auto span = [](const auto& m) { return std::span<const float>(m.data(), static_cast<std::size_t>(m.size())); };
    expect_close(key, "y", values(y.value()), span(ref.y), 1e-3);
    expect_close(key, "dx", values(leaves.x.grad().value()), span(ref.dx), 1e-3);
    expect_close(key, "dw", values(leaves.w.grad().value()), span(ref.dw), 1e-3);
    expect_close(key, "db", values(leaves.bias.grad().value()), span(ref.db), 1e-3);
  });
  for (auto _ : state) body(ref, leaves, in);
  state.counters["GFLOP"] = rate(3 * kForwardFlops / 1e9);  // backward: two GEMMs of the forward's size
  state.counters["frames"] = rate(double(kRows));
}

}  // namespace

void register_conv1d() {
  Variant reference{"reference", [](benchmark::State& s) {
                      run(s, [](Reference& ref, Leaves&, const Inputs& in) {
                        ref.step(in, mograd::num_threads());
                        benchmark::ClobberMemory();
                      });
                    }};
  Variant ours{"mograd", [](benchmark::State& s) {
                   run(s, [](Reference&, Leaves& leaves, const Inputs&) { benchmark::DoNotOptimize(leaves.step()); });
                 }};
  add_twins("conv1d", fmt::format("b{}_t{}_c{}to{}_k{}", kBatch, kFrames, kCin, kCout, kKernel), reference, ours);
}

}  // namespace bench
