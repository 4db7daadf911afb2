#include "tensor/ops_reduce.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <set>
#include <string>

#include "tensor/ops_elementwise.h"
#include "test_util.h"

namespace mograd {
namespace {

using test::Dims;
using test::throws_error;

enum class Op { sum, mean, max };

// Reduces `x` over `axes` (any sign, any order) with a plain loop over its elements.
std::pair<Dims, std::vector<double>> naive_reduce(const Tensor& x, std::vector<int> axes, bool keepdim, Op op) {
  Dims in = test::dims_of(x);
  const int r = static_cast<int>(in.size());
  std::set<int> red;
  for (int a : axes) red.insert(a < 0 ? a + r : a);
  Dims kept;  // output dims with reduced axes kept as 1
  std::int64_t count = 1;
  for (int i = 0; i < r; ++i) {
    kept.push_back(red.count(i) ? 1 : in[i]);
    if (red.count(i)) count *= in[i];
  }
  std::vector<double> acc(static_cast<std::size_t>(test::count(kept)),
                          op == Op::max ? -std::numeric_limits<double>::infinity() : 0.0);
  std::vector<double> v = x.to_vector();
  for (std::int64_t i = 0; i < test::count(in); ++i) {
    Dims idx = test::unravel(i, in);
    for (int a : red) idx[a] = 0;
    double& slot = acc[static_cast<std::size_t>(test::ravel(idx, kept))];
    slot = op == Op::max ? std::max(slot, v[i]) : slot + v[i];
  }
  if (op == Op::mean)
    for (double& s : acc) s /= static_cast<double>(count);
  Dims out;
  for (int i = 0; i < r; ++i)
    if (!red.count(i) || keepdim) out.push_back(kept[i]);
  return {out, acc};
}

Tensor run(Op op, const Tensor& x, const std::vector<int>& axes, bool keepdim) {
  switch (op) {
    case Op::sum: return sum(x, axes, keepdim);
    case Op::mean: return mean(x, axes, keepdim);
    case Op::max: return max(x, axes, keepdim);
  }
  return {};
}

const char* name(Op op) { return op == Op::sum ? "sum" : op == Op::mean ? "mean" : "max"; }

std::string axes_str(const std::vector<int>& axes) {
  std::string s = "{";
  for (int a : axes) s += std::to_string(a) + ",";
  return s + "}";
}

void check_against_naive(const Tensor& x, const std::vector<int>& axes, bool keepdim, double tol) {
  for (Op op : {Op::sum, Op::mean, Op::max}) {
    SCOPED_TRACE(std::string(name(op)) + " over " + axes_str(axes) + (keepdim ? " keepdim" : "") + " of " +
                 x.shape().str());
    auto [dims, want] = naive_reduce(x, axes, keepdim, op);
    Tensor y = run(op, x, axes, keepdim);
    ASSERT_EQ(y.shape(), test::shape_of(dims));
    EXPECT_EQ(y.dtype(), x.dtype());
    test::expect_close(y.to_vector(), want, tol);
  }
}

TEST(Reduce, SingleAxes) {
  Tensor x = test::random_tensor({3, 4, 5}, 1);
  for (int a : {0, 1, 2, -1, -2, -3})
    for (bool keep : {false, true}) check_against_naive(x, {a}, keep, 1e-14);
}

TEST(Reduce, MultipleAndNonContiguousAxes) {
  Tensor x = test::random_tensor({2, 3, 4, 5}, 2);
  const std::vector<std::vector<int>> cases = {{0, 2}, {1, 3}, {0, 3}, {0, 1, 3}, {3, 1}, {2, -4}, {-1, 0, 2},
                                               {1, 2}, {0, 1}, {2, 3}};
  for (const auto& axes : cases)
    for (bool keep : {false, true}) check_against_naive(x, axes, keep, 1e-14);
}

TEST(Reduce, AllAxes) {
  Tensor x = test::random_tensor({3, 4, 5}, 3);
  for (bool keep : {false, true}) check_against_naive(x, {0, 1, 2}, keep, 1e-14);
  EXPECT_EQ(sum(x, {0, 1, 2}).rank(), 0);
  EXPECT_EQ(sum(x, {0, 1, 2}, true).shape(), (Shape{1, 1, 1}));
  auto [d, want] = naive_reduce(x, {0, 1, 2}, false, Op::sum);
  Tensor s = sum_all(x), m = mean_all(x);
  EXPECT_EQ(s.rank(), 0);
  EXPECT_NEAR(s.item(), want[0], 1e-13);
  EXPECT_NEAR(m.item(), want[0] / 60.0, 1e-14);
  EXPECT_EQ(sum_all(Tensor::scalar(2.5)).item(), 2.5);
}

TEST(Reduce, SizeOneAndTrailingAxes) {
  Tensor x = test::random_tensor({1, 6, 1, 7}, 4);
  for (const std::vector<int>& axes : std::vector<std::vector<int>>{{0}, {2}, {0, 2}, {1, 3}, {3}, {0, 1}})
    for (bool keep : {false, true}) check_against_naive(x, axes, keep, 1e-14);
}

TEST(Reduce, EmptyAxisListIsACopy) {
  Tensor x = test::random_tensor({2, 3}, 5);
  Tensor y = sum(x, {});
  EXPECT_EQ(y.shape(), x.shape());
  EXPECT_EQ(y.to_vector(), x.to_vector());
  EXPECT_FALSE(y.shares_storage(x));
  EXPECT_EQ(mean(x, {}).to_vector(), x.to_vector());
}

TEST(Reduce, Float32) {
  Tensor x = test::random_tensor({4, 9, 6}, 6, Dtype::f32);
  for (const std::vector<int>& axes : std::vector<std::vector<int>>{{0}, {1}, {2}, {0, 2}, {0, 1, 2}})
    check_against_naive(x, axes, false, 1e-6);
}

TEST(Reduce, LargeTensorsTakeTheParallelPathCorrectly) {
  test::ThreadCount threads(2);
  Tensor rows = test::random_tensor({300, 1000}, 7);  // reduce the contiguous last axis
  check_against_naive(rows, {1}, false, 1e-12);
  check_against_naive(rows, {0}, false, 1e-12);  // column sums: [1, 300, 1000]
  Tensor cube = test::random_tensor({40, 50, 40}, 8);
  check_against_naive(cube, {1}, true, 1e-12);
  check_against_naive(cube, {0, 2}, false, 1e-12);
}

TEST(Reduce, EmptyAxisSumsToZero) {
  Tensor x = Tensor::zeros(Shape{3, 0, 2}, Dtype::f64);
  Tensor s = sum(x, {1});
  EXPECT_EQ(s.shape(), (Shape{3, 2}));
  EXPECT_EQ(s.to_vector(), std::vector<double>(6, 0.0));
  EXPECT_TRUE(throws_error([&] { (void)max(x, {1}); }, {"[max]", "[3, 0, 2]"}));
}

TEST(Reduce, AxisErrorsNameTheOp) {
  Tensor x = Tensor::zeros(Shape{3, 4, 5});
  EXPECT_TRUE(throws_error([&] { (void)sum(x, {3}); }, {"[sum]", "[3, 4, 5]"}));
  EXPECT_TRUE(throws_error([&] { (void)mean(x, {-4}); }, {"[mean]", "[3, 4, 5]"}));
  EXPECT_TRUE(throws_error([&] { (void)max(x, {0, 7}); }, {"[max]", "[3, 4, 5]"}));
  EXPECT_TRUE(throws_error([&] { (void)argmax_mask(x, 3); }, {"[argmax_mask]", "[3, 4, 5]"}));
}

TEST(Reduce, ReducedShape) {
  EXPECT_EQ(reduced_shape(Shape{2, 3, 4}, {0, -1}, false, "t"), (Shape{3}));
  EXPECT_EQ(reduced_shape(Shape{2, 3, 4}, {0, -1}, true, "t"), (Shape{1, 3, 1}));
  EXPECT_EQ(reduced_shape(Shape{2, 3, 4}, {}, false, "t"), (Shape{2, 3, 4}));
}

// ----------------------------------------------------------------------------------- sum_to

std::vector<double> naive_sum_to(const Tensor& x, const Dims& target) {
  Dims in = test::dims_of(x);
  std::vector<double> out(static_cast<std::size_t>(test::count(target)), 0.0), v = x.to_vector();
  std::size_t shift = in.size() - target.size();
  for (std::int64_t i = 0; i < test::count(in); ++i) {
    Dims idx = test::unravel(i, in), t(target.size());
    for (std::size_t j = 0; j < target.size(); ++j) t[j] = target[j] == 1 ? 0 : idx[j + shift];
    out[static_cast<std::size_t>(test::ravel(t, target))] += v[i];
  }
  return out;
}

TEST(SumTo, MatchesNaive) {
  Tensor x = test::random_tensor({2, 3, 4}, 9);
  for (const Dims& target : std::vector<Dims>{{3, 1}, {4}, {1, 1, 1}, {}, {2, 1, 4}, {1, 3, 4}, {1}, {3, 4}}) {
    SCOPED_TRACE(test::shape_of(target).str());
    Tensor y = sum_to(x, test::shape_of(target));
    ASSERT_EQ(y.shape(), test::shape_of(target));
    test::expect_close(y.to_vector(), naive_sum_to(x, target), 1e-14);
  }
  EXPECT_EQ(sum_to(x, x.shape()).to_vector(), x.to_vector());
}

TEST(SumTo, IsTheAdjointOfBroadcast) {
  // Summing a [B, T, C] tensor to [C] is what a bias gradient does.
  Tensor g = test::random_tensor({5, 7, 3}, 10);
  std::vector<double> want(3, 0.0), v = g.to_vector();
  for (std::size_t i = 0; i < v.size(); ++i) want[i % 3] += v[i];
  test::expect_close(sum_to(g, Shape{3}).to_vector(), want, 1e-14);
}

TEST(SumTo, Errors) {
  Tensor x = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { (void)sum_to(x, Shape{4}); }, {"[sum_to]", "[2, 3]", "[4]"}));
  EXPECT_TRUE(throws_error([&] { (void)sum_to(x, Shape{2, 2}); }, {"[sum_to]"}));
  EXPECT_TRUE(throws_error([&] { (void)sum_to(Tensor::zeros(Shape{3}), Shape{1, 3}); }, {"[sum_to]", "[3]", "[1, 3]"}));
}

// ------------------------------------------------------------------------------ argmax_mask

TEST(ArgmaxMask, MarksTheFirstMaximumAlongTheAxis) {
  // Integer values so that ties are common.
  Tensor x = test::random_tensor({4, 5, 6}, 11);
  std::vector<double> v = x.to_vector();
  for (double& e : v) e = std::floor(e * 2.0);  // in {-2, -1, 0, 1}
  x = Tensor::from(v, Shape{4, 5, 6}, Dtype::f64);
  const Dims dims{4, 5, 6};
  for (int axis : {0, 1, 2, -1}) {
    SCOPED_TRACE(axis);
    const int a = axis < 0 ? axis + 3 : axis;
    std::vector<double> want(v.size(), 0.0);
    for (std::int64_t i = 0; i < test::count(dims); ++i) {
      Dims idx = test::unravel(i, dims);
      if (idx[a] != 0) continue;  // one line per position with index 0 on the axis
      std::int64_t best = 0;
      double best_v = -std::numeric_limits<double>::infinity();
      for (std::int64_t r = 0; r < dims[a]; ++r) {
        Dims j = idx;
        j[a] = r;
        double e = v[static_cast<std::size_t>(test::ravel(j, dims))];
        if (e > best_v) best_v = e, best = r;
      }
      idx[a] = best;
      want[static_cast<std::size_t>(test::ravel(idx, dims))] = 1.0;
    }
    Tensor m = argmax_mask(x, axis);
    EXPECT_EQ(m.shape(), x.shape());
    EXPECT_EQ(m.to_vector(), want);
  }
}

TEST(ArgmaxMask, TiesGoToTheFirst) {
  Tensor x = Tensor::from({3, 1, 3, 2, 2, 2}, Shape{2, 3});
  EXPECT_EQ(argmax_mask(x, 1).to_vector(), (std::vector<double>{1, 0, 0, 1, 0, 0}));
  Tensor y = Tensor::from({5, 5, 4, 5}, Shape{2, 2});
  EXPECT_EQ(argmax_mask(y, 0).to_vector(), (std::vector<double>{1, 1, 0, 0}));
}

// The fused gradient of max against its composite, spread(g)·argmax_mask(x), on values
// with many ties, along every axis, on one thread and on the parallel path of two.
TEST(MaxBackward, MatchesTheMaskedSpread) {
  test::ThreadCount threads(2);
  for (const Dims& dims : {Dims{4, 5, 6}, Dims{64, 2, 300}}) {
    std::vector<double> v = test::random_tensor(dims, 13).to_vector();
    for (double& e : v) e = std::floor(e * 2.0);
    Tensor x = Tensor::from(v, test::shape_of(dims), Dtype::f64);
    for (int axis = 0; axis < 3; ++axis) {
      SCOPED_TRACE(axis);
      Dims kept = dims;
      kept[static_cast<std::size_t>(axis)] = 1;
      Tensor g = test::random_tensor(kept, 14);  // keepdim's shape, which broadcasts back to x's
      Tensor want = mul(broadcast_to(g, x.shape()), argmax_mask(x, axis));
      EXPECT_EQ(max_backward(x, g, axis).to_vector(), want.to_vector());
      EXPECT_EQ(max_backward(x, g.reshape(max(x, {axis}).shape()), axis).to_vector(), want.to_vector());
    }
  }
}

TEST(MaxBackward, Errors) {
  Tensor x = Tensor::zeros(Shape{3, 4});
  EXPECT_TRUE(throws_error([&] { (void)max_backward(x, Tensor::zeros(Shape{4}), 1); }, {"[max_backward]", "[3, 4]", "[4]"}));
}

// ---------------------------------------------------------------------------- determinism

std::vector<std::uint32_t> bits(const Tensor& t) {
  std::vector<std::uint32_t> b(static_cast<std::size_t>(t.numel()));
  std::memcpy(b.data(), t.data<float>(), b.size() * sizeof(float));
  return b;
}

TEST(Determinism, SumIsBitIdenticalAcrossThreadCounts) {
  Tensor x = test::random_tensor({1 << 20}, 12, Dtype::f32, -1.0, 3.0);
  std::vector<double> v = x.to_vector();
  double ref = 0.0;
  for (double e : v) ref += e;

  std::vector<std::vector<std::uint32_t>> all, rows, cols, means;
  Tensor m = x.reshape({1024, 1024});
  const int saved = num_threads();
  for (int t : {1, 2, 3}) {
    test::ThreadCount threads(t);
    Tensor s = sum_all(x);
    EXPECT_NEAR(s.item(), ref, 1e-5 * std::abs(ref)) << t << " threads";
    all.push_back(bits(s));
    rows.push_back(bits(sum(m, {1})));
    cols.push_back(bits(sum(m, {0})));
    means.push_back(bits(mean(x.reshape({16, 256, 256}), {0, 2})));
  }
  EXPECT_EQ(num_threads(), saved);
  for (std::size_t i = 1; i < all.size(); ++i) {
    EXPECT_EQ(all[i], all[0]) << "sum_all differs at thread count index " << i;
    EXPECT_EQ(rows[i], rows[0]) << "row sums differ at thread count index " << i;
    EXPECT_EQ(cols[i], cols[0]) << "column sums differ at thread count index " << i;
    EXPECT_EQ(means[i], means[0]) << "mean differs at thread count index " << i;
  }
}

}  // namespace
}  // namespace mograd
