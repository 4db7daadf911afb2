#include "tensor/cpu_features.h"

#include <fmt/format.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "tensor/packed_gemv.h"
#include "tensor/simd.h"
#include "tensor/tile_gemm.h"

#ifndef MOGRAD_ARCH
#define MOGRAD_ARCH "unknown"
#endif

namespace mograd {
namespace {

struct Isa {
  const char* name;
  bool compiled;
  bool (*present)();
};

// __builtin_cpu_supports takes a literal, hence one function per feature.
#define MOGRAD_FEATURE(flag, macro_defined)                                              \
  Isa {                                                                                  \
    flag, macro_defined, [] { return static_cast<bool>(__builtin_cpu_supports(flag)); } \
  }

#if defined(__SSE4_2__)
constexpr bool kSse42 = true;
#else
constexpr bool kSse42 = false;
#endif
#if defined(__AVX2__)
constexpr bool kAvx2 = true;
#else
constexpr bool kAvx2 = false;
#endif
#if defined(__FMA__)
constexpr bool kFma = true;
#else
constexpr bool kFma = false;
#endif
#if defined(__AVX512F__)
constexpr bool kAvx512f = true;
#else
constexpr bool kAvx512f = false;
#endif
#if defined(__AVX512BW__)
constexpr bool kAvx512bw = true;
#else
constexpr bool kAvx512bw = false;
#endif
#if defined(__AVX512BF16__)
constexpr bool kAvx512bf16 = true;
#else
constexpr bool kAvx512bf16 = false;
#endif

const Isa kIsas[] = {MOGRAD_FEATURE("sse4.2", kSse42),       MOGRAD_FEATURE("avx2", kAvx2),
                     MOGRAD_FEATURE("fma", kFma),            MOGRAD_FEATURE("avx512f", kAvx512f),
                     MOGRAD_FEATURE("avx512bw", kAvx512bw), MOGRAD_FEATURE("avx512bf16", kAvx512bf16)};

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "unknown";
}

// Runs before any other static initialiser and is compiled for the x86-64 baseline, so it
// can itself run on the CPU it is about to refuse.
__attribute__((target("arch=x86-64"), constructor(101))) void refuse_a_cpu_without_the_build_isa() {
  __builtin_cpu_init();
  for (const Isa& isa : kIsas) {
    if (!isa.compiled || isa.present()) continue;
    const char* parts[] = {"mograd: this binary was built for -march=", MOGRAD_ARCH, " and needs ", isa.name,
                           ", which this CPU lacks: rebuild it on this machine (make), or build the x86-64-v3 or "
                           "x86-64 preset (docs/building.md, \"Builds\")\n"};
    for (const char* p : parts) {
      if (write(STDERR_FILENO, p, std::strlen(p)) < 0) break;
    }
    _exit(70);
  }
}

}  // namespace

CpuReport cpu_report() {
  CpuReport r;
  r.model = cpu_model();
  r.arch = MOGRAD_ARCH;
  __builtin_cpu_init();
  for (const Isa& isa : kIsas) r.features.push_back({isa.name, isa.compiled, isa.present()});
  const TileShape t = tile_shape<float>();
  r.kernels = {
      {"SIMD packets", fmt::format("{} ({} floats, {} vector registers, {})", simd::packet_isa(), simd::kLanes<float>,
                                   simd::kVectorRegisters, simd::kFusedMultiplyAdd ? "FMA" : "no FMA")},
      {"LSTM and conv1d products", fmt::format("register tile of {} rows x {} packets ({} x {} floats); one row: {} packets",
                                               t.rows, t.packets, t.rows, t.packets * t.lanes, t.single_row_packets)},
      {"matmul",
       fmt::format("Eigen {}.{}.{} GEMM in fixed blocks", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
      {"streamed cleaner, float32", fmt::format("packed panels of up to {} packets", simd::kVectorRegisters / 2)},
      {"streamed cleaner, --bf16", bf16_kernel_path()},
  };
  return r;
}

}  // namespace mograd
