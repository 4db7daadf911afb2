#pragma once
// What this build of mograd was compiled for, what the CPU it runs on has, and which kernel
// path each hot product takes here: `mograd info --cpu` prints it. A binary built for an
// instruction set the CPU lacks (a -march=native build copied to an older machine) stops
// at start with one line naming the missing set, rather than dying of SIGILL somewhere
// inside a kernel (cpu_features.cpp).
#include <string>
#include <utility>
#include <vector>

namespace mograd {

struct CpuFeature {
  const char* name;  // as /proc/cpuinfo spells it: "avx2", "avx512f", ...
  bool compiled;     // the build's kernels use it
  bool present;      // this CPU has it
};

struct CpuReport {
  std::string model;  // "AMD EPYC 7B13", from /proc/cpuinfo (or "unknown")
  std::string arch;   // the build's -march (CMake's MOGRAD_ARCH)
  std::vector<CpuFeature> features;
  // (product, the path it takes on this build), e.g. {"LSTM and conv1d tiles", "6 rows x 4 packets"}.
  std::vector<std::pair<std::string, std::string>> kernels;
};

CpuReport cpu_report();

}  // namespace mograd
