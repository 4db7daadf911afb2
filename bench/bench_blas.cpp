// Eigen's GEMM, which each of matmul's fixed blocks runs single-threaded (tensor/ops_linalg.cpp),
// against the BLAS libraries Debian ships, each held to one thread, at the block shapes
// the three models' products are cut into: which GEMM this machine should use inside the
// blocks. The libraries are opened at run time (dlopen, one private namespace each), so the
// benchmark needs none of them to build and measures whichever are installed:
// libopenblas0-serial / -pthread / -openmp and libblis4-openmp / -pthread / -serial.
// Ratios: Eigen / the library (> 1: Eigen is faster).
#include <dlfcn.h>

#include <Eigen/Core>
#include <fmt/format.h>
#include <functional>
#include <string>
#include <vector>

#include "bench/bench.h"
#include "tensor/random.h"

namespace bench {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
// cblas_sgemm(layout, transa, transb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc)
using Sgemm = void (*)(int, int, int, int, int, int, float, const float*, int, const float*, int, float, float*, int);
constexpr int kRowMajor = 101, kNoTrans = 111;

struct Blas {
  std::string name;  // "openblas-pthread"
  Sgemm sgemm;
};

// Each installed library, held to one thread (a block is one thread's work).
std::vector<Blas> installed() {
  const std::string dir = "/usr/lib/x86_64-linux-gnu/";
  const std::pair<const char*, const char*> candidates[] = {
      {"openblas-serial", "openblas-serial/libblas.so.3"}, {"openblas-pthread", "openblas-pthread/libopenblas.so.0"},
      {"openblas-openmp", "openblas-openmp/libopenblas.so.0"}, {"blis-openmp", "blis-openmp/libblis.so.4"},
      {"blis-pthread", "blis-pthread/libblis.so.4"},          {"blis-serial", "blis-serial/libblis.so.4"}};
  std::vector<Blas> out;
  for (const auto& [name, file] : candidates) {
    void* lib = dlopen((dir + file).c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib) continue;
    auto sgemm = reinterpret_cast<Sgemm>(dlsym(lib, "cblas_sgemm"));
    if (!sgemm) continue;
    if (auto set = reinterpret_cast<void (*)(int)>(dlsym(lib, "openblas_set_num_threads"))) set(1);
    if (auto set = reinterpret_cast<void (*)(long)>(dlsym(lib, "bli_thread_set_num_threads"))) set(1);
    out.push_back({name, sgemm});
  }
  return out;
}

struct Block {
  int m, k, n;  // [m, k] · [k, n]
  std::string name() const { return fmt::format("{}x{}x{}", m, k, n); }
};

struct Operands {
  RowMajor a, b, c;
  explicit Operands(const Block& d) : a(RowMajor::Random(d.m, d.k)), b(RowMajor::Random(d.k, d.n)), c(d.m, d.n) {}
};

template <class Body> void run(benchmark::State& state, const Block& d, Body body) {
  mograd::set_num_threads(1);
  Operands o(d);
  for (auto _ : state) {
    body(o);
    benchmark::ClobberMemory();
  }
  state.counters["GFLOP"] = rate(2.0 * d.m * d.n * d.k / 1e9);
}

}  // namespace

void register_blas() {
  // One block each of: the cleaner's output layer over B·T = 2048 rows (8 blocks of 256),
  // a 512-wide product of the same rows, a weight gradient's long inner dimension, a
  // small-batch layer, and the 1024³ peak's block (8 of 128 rows).
  const std::vector<Block> blocks{{256, 128, 34}, {256, 128, 512}, {128, 2048, 128}, {32, 256, 512}, {128, 1024, 1024}};
  const std::vector<Blas> libraries = installed();
  // Registered as add_twins would (bench.h), but Eigen once per block against every library.
  auto add = [](const std::string& variant, const Block& d, std::function<void(benchmark::State&)> fn) {
    benchmark::RegisterBenchmark(("blas/" + variant + "/" + d.name()).c_str(), fn)
        ->ArgName("threads")
        ->Arg(1)
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
  };
  for (const Block& d : blocks) {
    if (libraries.empty()) break;
    add("eigen", d, [d](benchmark::State& s) { run(s, d, [](Operands& o) { o.c.noalias() = o.a * o.b; }); });
    for (const Blas& lib : libraries)
      add(lib.name, d, [d, f = lib.sgemm](benchmark::State& s) {
        run(s, d, [&](Operands& o) {
          f(kRowMajor, kNoTrans, kNoTrans, static_cast<int>(o.a.rows()), static_cast<int>(o.b.cols()),
            static_cast<int>(o.a.cols()), 1.f, o.a.data(), static_cast<int>(o.a.cols()), o.b.data(),
            static_cast<int>(o.b.cols()), 0.f, o.c.data(), static_cast<int>(o.c.cols()));
        });
      });
  }
}

}  // namespace bench
