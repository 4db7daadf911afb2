#pragma once
// Helpers shared by the tensor/ tests: deterministic test data (from std::mt19937_64, not
// mograd's own generator), row-major index arithmetic written out naively, and a check
// that a call throws mograd::Error with a message naming what it should.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "tensor/parallel.h"
#include "tensor/tensor.h"

namespace mograd::test {

using Dims = std::vector<std::int64_t>;

// Uniform doubles in [lo, hi), from the test's own generator.
inline std::vector<double> random_values(std::size_t n, std::uint64_t seed, double lo = -1.0, double hi = 1.0) {
  std::mt19937_64 rng(seed);
  std::vector<double> v(n);
  for (double& x : v) x = lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  return v;
}

inline std::int64_t count(const Dims& dims) {
  std::int64_t n = 1;
  for (std::int64_t d : dims) n *= d;
  return n;
}

inline Shape shape_of(const Dims& dims) { return Shape(std::span<const std::int64_t>(dims)); }

inline Tensor random_tensor(const Dims& dims, std::uint64_t seed, Dtype dtype = Dtype::f64, double lo = -1.0,
                            double hi = 1.0) {
  std::vector<double> v = random_values(static_cast<std::size_t>(count(dims)), seed, lo, hi);
  return Tensor::from(v, shape_of(dims), dtype);
}

// Row-major multi-index of `flat` in `dims`.
inline Dims unravel(std::int64_t flat, const Dims& dims) {
  Dims idx(dims.size());
  for (int i = static_cast<int>(dims.size()) - 1; i >= 0; --i) {
    idx[i] = flat % dims[i];
    flat /= dims[i];
  }
  return idx;
}

inline std::int64_t ravel(const Dims& idx, const Dims& dims) {
  std::int64_t flat = 0;
  for (std::size_t i = 0; i < dims.size(); ++i) flat = flat * dims[i] + idx[i];
  return flat;
}

inline Dims dims_of(const Tensor& t) { return t.shape().vec(); }

// Σ a_i b_i, over the elements as doubles.
inline double dot(const Tensor& a, const Tensor& b) {
  std::vector<double> x = a.to_vector(), y = b.to_vector();
  EXPECT_EQ(x.size(), y.size());
  double s = 0.0;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) s += x[i] * y[i];
  return s;
}

// Passes when f() throws mograd::Error whose message contains every one of `parts`.
template <class F>
::testing::AssertionResult throws_error(F&& f, std::initializer_list<std::string_view> parts) {
  try {
    f();
  } catch (const Error& e) {
    std::string msg = e.what();
    for (std::string_view p : parts)
      if (msg.find(p) == std::string::npos)
        return ::testing::AssertionFailure() << "message \"" << msg << "\" does not contain \"" << p << "\"";
    return ::testing::AssertionSuccess() << msg;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw something other than mograd::Error: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

// Sets the thread count for a scope and restores the previous one after it.
class ThreadCount {
 public:
  explicit ThreadCount(int n) : saved_(num_threads()) { set_num_threads(n); }
  ~ThreadCount() { set_num_threads(saved_); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int saved_;
};

// Elementwise comparison with an absolute-plus-relative tolerance.
inline void expect_close(const std::vector<double>& got, const std::vector<double>& want, double tol,
                         const char* what = "") {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (std::isnan(want[i])) {
      EXPECT_TRUE(std::isnan(got[i])) << what << " at " << i;
      continue;
    }
    EXPECT_NEAR(got[i], want[i], tol * (1.0 + std::abs(want[i]))) << what << " at flat index " << i;
  }
}

}  // namespace mograd::test
