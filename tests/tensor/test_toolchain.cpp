// A guard for the compiler rather than for tensor/.
//
// GCC 12.2 (Debian 12.2.0-14) with AVX-512 tuning (-march=native on this machine's Xeon,
// and also -march=x86-64-v4 / skylake-avx512 / -mtune=skylake-avx512) miscompiles some
// 4 x 64-bit constants of the form {a, a, 0, 0}: the RTL expander turns the 256-bit
// constant into a broadcast of a, so std::vector<double>{1, 1, 0, 0} holds {1, 1, 1, 1}.
// The SLP vectoriser creates such constants; -fno-tree-slp-vectorize (or another
// compiler, e.g. clang 14) avoids it. Kernels and tests are built with the same flags
// (mograd_options), so when this fails nothing else in the binary can be trusted.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace {

TEST(Toolchain, FourElementConstantInitialisersAreNotBroadcast) {
  std::vector<double> d{1, 1, 0, 0};
  std::vector<std::int64_t> i{1, 1, 0, 0};
  EXPECT_EQ(d[2], 0.0) << "std::vector<double>{1, 1, 0, 0} was miscompiled: see the comment in this file";
  EXPECT_EQ(d[3], 0.0);
  EXPECT_EQ(i[2], 0) << "std::vector<std::int64_t>{1, 1, 0, 0} was miscompiled: see the comment in this file";
  EXPECT_EQ(i[3], 0);
}

}  // namespace
