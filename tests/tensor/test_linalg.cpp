#include "tensor/ops_linalg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "test_util.h"

namespace mograd {
namespace {

using test::throws_error;

// op(A)[i, p] for A stored row-major as [rows, cols]; transposed when `t`.
double op_at(const std::vector<double>& a, std::int64_t cols, bool t, std::int64_t i, std::int64_t p) {
  return t ? a[static_cast<std::size_t>(p * cols + i)] : a[static_cast<std::size_t>(i * cols + p)];
}

// op(a) · op(b) with a triple loop; a and b hold one matrix each, stored as given.
std::vector<double> naive_matmul(const std::vector<double>& a, const std::vector<double>& b, std::int64_t m,
                                 std::int64_t k, std::int64_t n, bool ta, bool tb) {
  std::vector<double> c(static_cast<std::size_t>(m * n), 0.0);
  const std::int64_t a_cols = ta ? m : k, b_cols = tb ? k : n;
  for (std::int64_t i = 0; i < m; ++i)
    for (std::int64_t j = 0; j < n; ++j) {
      double s = 0.0;
      for (std::int64_t p = 0; p < k; ++p) s += op_at(a, a_cols, ta, i, p) * op_at(b, b_cols, tb, p, j);
      c[static_cast<std::size_t>(i * n + j)] = s;
    }
  return c;
}

struct Dims3 {
  std::int64_t m, k, n;
};

void check_matmul(Dims3 d, bool ta, bool tb, Dtype dt, double tol, std::uint64_t seed) {
  SCOPED_TRACE(::testing::Message() << d.m << "x" << d.k << "x" << d.n << " ta=" << ta << " tb=" << tb);
  Tensor a = test::random_tensor(ta ? test::Dims{d.k, d.m} : test::Dims{d.m, d.k}, seed, dt);
  Tensor b = test::random_tensor(tb ? test::Dims{d.n, d.k} : test::Dims{d.k, d.n}, seed + 1, dt);
  Tensor c = matmul(a, b, ta, tb);
  ASSERT_EQ(c.shape(), (Shape{d.m, d.n}));
  EXPECT_EQ(c.dtype(), dt);
  test::expect_close(c.to_vector(), naive_matmul(a.to_vector(), b.to_vector(), d.m, d.k, d.n, ta, tb), tol);
}

TEST(Matmul, AllTransposeCombinationsFloat64) {
  for (Dims3 d : {Dims3{7, 5, 3}, Dims3{1, 9, 1}, Dims3{4, 1, 6}, Dims3{3, 3, 3}})
    for (bool ta : {false, true})
      for (bool tb : {false, true}) check_matmul(d, ta, tb, Dtype::f64, 1e-13, 100);
}

TEST(Matmul, AllTransposeCombinationsFloat32) {
  for (bool ta : {false, true})
    for (bool tb : {false, true}) check_matmul({7, 5, 3}, ta, tb, Dtype::f32, 1e-5, 200);
}

TEST(Matmul, LargerThanOneGemmBlock) {
  test::ThreadCount threads(2);
  for (bool ta : {false, true})
    for (bool tb : {false, true}) check_matmul({67, 129, 33}, ta, tb, Dtype::f64, 1e-12, 300);
}

// Products large enough for Eigen to thread (its blocking of k then depends on the thread
// count): the same bits at 1, 2 and 3 threads, whichever way they are cut. The weight
// gradient's shape (a long inner dimension) is the one Eigen's threading changed.
TEST(Matmul, TheSameBitsAtAnyThreadCount) {
  for (Dims3 d : {Dims3{256, 3200, 34}, Dims3{34, 3200, 256}, Dims3{128, 1024, 128}, Dims3{3200, 256, 34}, Dims3{2, 60000, 3}})
    for (bool ta : {false, true})
      for (bool tb : {false, true}) {
        SCOPED_TRACE(::testing::Message() << d.m << "x" << d.k << "x" << d.n << " ta=" << ta << " tb=" << tb);
        Tensor a = test::random_tensor(ta ? test::Dims{d.k, d.m} : test::Dims{d.m, d.k}, 500, Dtype::f32);
        Tensor b = test::random_tensor(tb ? test::Dims{d.n, d.k} : test::Dims{d.k, d.n}, 501, Dtype::f32);
        std::vector<Tensor> c;
        for (int threads : {1, 2, 3}) {
          test::ThreadCount t(threads);
          c.push_back(matmul(a, b, ta, tb));
        }
        for (std::size_t i = 1; i < c.size(); ++i)
          EXPECT_EQ(0, std::memcmp(c[0].raw(), c[i].raw(), c[0].nbytes())) << "thread count #" << i;
      }
}

TEST(Matmul, EmptyInnerDimensionGivesZeros) {
  Tensor c = matmul(Tensor::zeros(Shape{3, 0}, Dtype::f64), Tensor::zeros(Shape{0, 4}, Dtype::f64));
  EXPECT_EQ(c.shape(), (Shape{3, 4}));
  EXPECT_EQ(c.to_vector(), std::vector<double>(12, 0.0));
}

TEST(Matmul, InnerDimensionMismatchNamesBothShapes) {
  Tensor a = Tensor::zeros(Shape{2, 3}), b = Tensor::zeros(Shape{4, 5});
  EXPECT_TRUE(throws_error([&] { (void)matmul(a, b); }, {"[matmul]", "[2, 3]", "[4, 5]"}));
  // [2, 3]ᵀ · [4, 5]: inner 2 vs 4
  EXPECT_TRUE(throws_error([&] { (void)matmul(a, b, true, false); }, {"[matmul]", "[2, 3]", "[4, 5]"}));
  // Transposing b makes [2, 3] · [3, 4]ᵀ work, [2, 3] · [4, 3] without it does not.
  EXPECT_NO_THROW((void)matmul(a, Tensor::zeros(Shape{4, 3}), false, true));
  EXPECT_TRUE(throws_error([&] { (void)matmul(a, Tensor::zeros(Shape{4, 3})); }, {"[matmul]", "[2, 3]", "[4, 3]"}));
}

TEST(Matmul, OtherErrors) {
  EXPECT_TRUE(throws_error([] { (void)matmul(Tensor::zeros(Shape{2, 3, 4}), Tensor::zeros(Shape{4, 2})); },
                           {"[matmul]", "[2, 3, 4]"}));
  EXPECT_TRUE(throws_error([] { (void)matmul(Tensor::zeros(Shape{3}), Tensor::zeros(Shape{3, 2})); }, {"[matmul]"}));
  EXPECT_TRUE(throws_error([] { (void)matmul(Tensor::zeros(Shape{2, 3}), Tensor::zeros(Shape{3, 2}, Dtype::f64)); },
                           {"[matmul]", "float32", "float64"}));
}

// ------------------------------------------------------------------------------------- bmm

void check_bmm(std::int64_t batch, Dims3 d, bool ta, bool tb, std::uint64_t seed, double tol) {
  SCOPED_TRACE(::testing::Message() << "B=" << batch << " " << d.m << "x" << d.k << "x" << d.n << " ta=" << ta
                                    << " tb=" << tb);
  Tensor a = test::random_tensor(ta ? test::Dims{batch, d.k, d.m} : test::Dims{batch, d.m, d.k}, seed);
  Tensor b = test::random_tensor(tb ? test::Dims{batch, d.n, d.k} : test::Dims{batch, d.k, d.n}, seed + 1);
  Tensor c = bmm(a, b, ta, tb);
  ASSERT_EQ(c.shape(), (Shape{batch, d.m, d.n}));
  std::vector<double> va = a.to_vector(), vb = b.to_vector(), want;
  for (std::int64_t i = 0; i < batch; ++i) {
    std::vector<double> ai(va.begin() + i * d.m * d.k, va.begin() + (i + 1) * d.m * d.k);
    std::vector<double> bi(vb.begin() + i * d.k * d.n, vb.begin() + (i + 1) * d.k * d.n);
    std::vector<double> ci = naive_matmul(ai, bi, d.m, d.k, d.n, ta, tb);
    want.insert(want.end(), ci.begin(), ci.end());
  }
  test::expect_close(c.to_vector(), want, tol);
}

TEST(Bmm, MatchesNaivePerBatch) {
  test::ThreadCount threads(2);
  for (bool ta : {false, true})
    for (bool tb : {false, true}) {
      check_bmm(5, {7, 5, 3}, ta, tb, 400, 1e-13);  // many small products, spread over threads
      check_bmm(1, {7, 5, 3}, ta, tb, 410, 1e-13);  // fewer products than threads
    }
}

TEST(Bmm, LargeProductsOneAtATime) {
  test::ThreadCount threads(2);
  check_bmm(2, {130, 130, 130}, false, true, 420, 1e-12);  // m·n·k above the per-thread limit
}

TEST(Bmm, Errors) {
  EXPECT_TRUE(throws_error([] { (void)bmm(Tensor::zeros(Shape{2, 3, 4}), Tensor::zeros(Shape{3, 4, 5})); },
                           {"[bmm]", "[2, 3, 4]", "[3, 4, 5]"}));
  EXPECT_TRUE(throws_error([] { (void)bmm(Tensor::zeros(Shape{2, 3, 4}), Tensor::zeros(Shape{2, 5, 5})); },
                           {"[bmm]", "[2, 3, 4]", "[2, 5, 5]"}));
  EXPECT_TRUE(throws_error([] { (void)bmm(Tensor::zeros(Shape{3, 4}), Tensor::zeros(Shape{4, 5})); }, {"[bmm]"}));
}

// ----------------------------------------------------------------------------- matmul_into

TEST(MatmulInto, AccumulatesWithBeta) {
  const Dims3 d{7, 5, 3};
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (double beta : {0.0, 1.0, 0.5, -2.0}) {
        SCOPED_TRACE(::testing::Message() << "ta=" << ta << " tb=" << tb << " beta=" << beta);
        Tensor a = test::random_tensor(ta ? test::Dims{d.k, d.m} : test::Dims{d.m, d.k}, 500);
        Tensor b = test::random_tensor(tb ? test::Dims{d.n, d.k} : test::Dims{d.k, d.n}, 501);
        Tensor out = test::random_tensor({d.m, d.n}, 502);
        const double* before_ptr = out.data<double>();
        std::vector<double> c0 = out.to_vector();
        std::vector<double> ab = naive_matmul(a.to_vector(), b.to_vector(), d.m, d.k, d.n, ta, tb);
        matmul_into(out, a, b, ta, tb, beta);
        EXPECT_EQ(out.data<double>(), before_ptr);  // written in place
        std::vector<double> want(ab.size());
        for (std::size_t i = 0; i < ab.size(); ++i) want[i] = beta * c0[i] + ab[i];
        test::expect_close(out.to_vector(), want, 1e-13);
      }
}

TEST(MatmulInto, BetaZeroIgnoresGarbageInTheOutput) {
  Tensor a = test::random_tensor({4, 3}, 510), b = test::random_tensor({3, 2}, 511);
  Tensor out = Tensor::full(Shape{4, 2}, std::numeric_limits<double>::quiet_NaN(), Dtype::f64);
  matmul_into(out, a, b, false, false, 0.0);
  test::expect_close(out.to_vector(), naive_matmul(a.to_vector(), b.to_vector(), 4, 3, 2, false, false), 1e-14);
}

TEST(MatmulInto, WritesIntoAView) {
  Tensor big = Tensor::zeros(Shape{6, 2}, Dtype::f64);
  Tensor rows = big.narrow_rows(2, 4);
  Tensor a = test::random_tensor({2, 3}, 520), b = test::random_tensor({3, 2}, 521);
  matmul_into(rows, a, b, false, false, 1.0);
  std::vector<double> want(12, 0.0), ab = naive_matmul(a.to_vector(), b.to_vector(), 2, 3, 2, false, false);
  std::copy(ab.begin(), ab.end(), want.begin() + 4);
  test::expect_close(big.to_vector(), want, 1e-14);
}

TEST(MatmulInto, Errors) {
  Tensor a = Tensor::zeros(Shape{2, 3}), b = Tensor::zeros(Shape{3, 4});
  Tensor wrong = Tensor::zeros(Shape{2, 5});
  EXPECT_TRUE(throws_error([&] { matmul_into(wrong, a, b, false, false, 0.0); }, {"[matmul]", "[2, 5]"}));
  Tensor out = Tensor::zeros(Shape{2, 4});
  EXPECT_TRUE(throws_error([&] { matmul_into(out, a, Tensor::zeros(Shape{4, 4}), false, false, 0.0); },
                           {"[matmul]", "[2, 3]", "[4, 4]"}));
  // Operands that are not matrices are rejected, not read past their rank.
  Tensor vec = Tensor::zeros(Shape{3});
  EXPECT_TRUE(throws_error([&] { matmul_into(out, vec, b, false, false, 0.0); }, {"[matmul]", "[3]", "[3, 4]"}));
  EXPECT_TRUE(throws_error([&] { matmul_into(out, a, Tensor::zeros(Shape{2, 3, 4}), false, false, 0.0); },
                           {"[matmul]", "[2, 3, 4]"}));
  // A rank-1 operand whose view offset happens to match: must still be rejected, not read
  // as a [4, 4] matrix from a 4-element vector.
  Tensor a_view = Tensor::arange(8).narrow_rows(4, 8);                  // [4], offset 4
  Tensor b_view = Tensor::zeros(Shape{5, 4}).narrow_rows(1, 5);         // [4, 4], offset 4
  Tensor out44 = Tensor::zeros(Shape{4, 4});
  EXPECT_TRUE(throws_error([&] { matmul_into(out44, a_view, b_view, true, false, 0.0); }, {"[matmul]", "[4]"}));
  Tensor out64 = Tensor::zeros(Shape{2, 4}, Dtype::f64);
  EXPECT_TRUE(throws_error([&] { matmul_into(out64, a, b, false, false, 0.0); }, {"[matmul]", "float64"}));
}

}  // namespace
}  // namespace mograd
