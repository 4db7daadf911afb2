#include "tensor/ops_shape.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <string>

#include "test_util.h"

namespace mograd {
namespace {

using test::Dims;
using test::throws_error;

std::string perm_str(const std::vector<int>& p) {
  std::string s;
  for (int a : p) s += std::to_string(a) + " ";
  return s;
}

// out[i_0, ..., i_{r-1}] = x[j] with j[perm[k]] = i_k.
std::vector<double> naive_permute(const Tensor& x, const std::vector<int>& perm, Dims& out_dims) {
  Dims in = test::dims_of(x);
  out_dims.clear();
  for (int p : perm) out_dims.push_back(in[p]);
  std::vector<double> v = x.to_vector(), out(v.size());
  for (std::int64_t i = 0; i < test::count(out_dims); ++i) {
    Dims oi = test::unravel(i, out_dims), ii(in.size());
    for (std::size_t k = 0; k < perm.size(); ++k) ii[perm[k]] = oi[k];
    out[i] = v[test::ravel(ii, in)];
  }
  return out;
}

void check_all_permutations(const Dims& dims, std::uint64_t seed) {
  Tensor x = test::random_tensor(dims, seed);
  std::vector<int> perm(dims.size());
  std::iota(perm.begin(), perm.end(), 0);
  int tried = 0;
  do {
    SCOPED_TRACE(perm_str(perm));
    Dims out_dims;
    std::vector<double> want = naive_permute(x, perm, out_dims);
    Tensor y = permute(x, perm);
    ASSERT_EQ(y.shape(), test::shape_of(out_dims));
    EXPECT_FALSE(y.shares_storage(x));
    EXPECT_EQ(y.to_vector(), want);
    ++tried;
  } while (std::next_permutation(perm.begin(), perm.end()));
  EXPECT_GT(tried, 1);
}

TEST(Permute, Rank3AllPermutations) { check_all_permutations({2, 3, 4}, 1); }
TEST(Permute, Rank4AllPermutations) { check_all_permutations({2, 3, 4, 5}, 2); }
TEST(Permute, WithSizeOneAxes) { check_all_permutations({3, 1, 4, 1}, 3); }
TEST(Permute, Rank2AndRank1) {
  check_all_permutations({5, 7}, 4);
  Tensor v = test::random_tensor({6}, 5);
  EXPECT_EQ(permute(v, {0}).to_vector(), v.to_vector());
}

TEST(Permute, Float32AndLarge) {
  test::ThreadCount threads(2);
  for (const std::vector<int>& perm : std::vector<std::vector<int>>{{1, 0, 2}, {2, 0, 1}, {0, 2, 1}}) {
    SCOPED_TRACE(perm_str(perm));
    Tensor x = test::random_tensor({64, 40, 48}, 6, Dtype::f32);
    Dims out_dims;
    std::vector<double> want = naive_permute(x, perm, out_dims);
    Tensor y = permute(x, perm);
    EXPECT_EQ(y.dtype(), Dtype::f32);
    EXPECT_EQ(y.to_vector(), want);
  }
}

TEST(Permute, InversePermutationUndoes) {
  const std::vector<std::vector<int>> perms = {{2, 0, 3, 1}, {3, 2, 1, 0}, {0, 1, 2, 3}, {1, 3, 0, 2}};
  Tensor x = test::random_tensor({2, 3, 4, 5}, 7);
  for (const auto& p : perms) {
    SCOPED_TRACE(perm_str(p));
    std::vector<int> inv = inverse_permutation(p);
    ASSERT_EQ(inv.size(), p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      EXPECT_EQ(p[inv[i]], static_cast<int>(i));
      EXPECT_EQ(inv[p[i]], static_cast<int>(i));
    }
    Tensor back = permute(permute(x, p), inv);
    EXPECT_EQ(back.shape(), x.shape());
    EXPECT_EQ(back.to_vector(), x.to_vector());
  }
  EXPECT_EQ(inverse_permutation({1, 2, 0}), (std::vector<int>{2, 0, 1}));
}

TEST(Permute, Errors) {
  Tensor x = Tensor::zeros(Shape{2, 3, 4});
  EXPECT_TRUE(throws_error([&] { (void)permute(x, {0, 0, 1}); }, {"[permute]"}));
  EXPECT_TRUE(throws_error([&] { (void)permute(x, {0, 1}); }, {"[permute]", "3"}));
  EXPECT_TRUE(throws_error([&] { (void)permute(x, {0, 1, 3}); }, {"[permute]"}));
  EXPECT_TRUE(throws_error([&] { (void)permute(x, {0, 1, 2, 3}); }, {"[permute]"}));
  EXPECT_TRUE(throws_error([&] { (void)permute(x, {-1, 0, 1}); }, {"[permute]"}));
}

TEST(Transpose, SwapsTwoAxes) {
  Tensor x = test::random_tensor({2, 3, 4}, 8);
  Dims d;
  EXPECT_EQ(transpose(x, 0, 2).to_vector(), naive_permute(x, {2, 1, 0}, d));
  EXPECT_EQ(transpose(x, -1, -2).to_vector(), naive_permute(x, {0, 2, 1}, d));
  EXPECT_EQ(transpose(x, -1, -2).shape(), (Shape{2, 4, 3}));
  EXPECT_EQ(transpose(x, 1, 1).to_vector(), x.to_vector());
  EXPECT_TRUE(throws_error([&] { (void)transpose(x, 0, 3); }, {"[transpose]", "[2, 3, 4]"}));
}

// ---------------------------------------------------------------------------------- concat

TEST(Concat, AlongEachAxis) {
  const Dims base{2, 3, 4};
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE(axis);
    // Three parts with sizes 1, 2 and 3 along `axis`.
    std::vector<Tensor> parts;
    std::vector<Dims> pd;
    for (std::int64_t size : {1, 2, 3}) {
      Dims d = base;
      d[axis] = size;
      pd.push_back(d);
      parts.push_back(test::random_tensor(d, 10 + static_cast<std::uint64_t>(size)));
    }
    Dims out = base;
    out[axis] = 6;
    std::vector<double> want(static_cast<std::size_t>(test::count(out)));
    for (std::int64_t i = 0; i < test::count(out); ++i) {
      Dims idx = test::unravel(i, out);
      std::size_t p = 0;
      while (idx[axis] >= pd[p][axis]) idx[axis] -= pd[p++][axis];
      want[i] = parts[p].to_vector()[test::ravel(idx, pd[p])];
    }
    Tensor y = concat(parts, axis);
    ASSERT_EQ(y.shape(), test::shape_of(out));
    EXPECT_EQ(y.to_vector(), want);
    EXPECT_EQ(concat(parts, axis - 3).to_vector(), want);  // the same axis, counted from the end
  }
}

TEST(Concat, SinglePartAndEmptyPart) {
  Tensor a = test::random_tensor({2, 3}, 20);
  EXPECT_EQ(concat({a}, 1).to_vector(), a.to_vector());
  EXPECT_EQ(concat({a, Tensor::zeros(Shape{2, 0}, Dtype::f64)}, 1).to_vector(), a.to_vector());
}

TEST(Concat, Errors) {
  Tensor a = Tensor::zeros(Shape{2, 3}), b = Tensor::zeros(Shape{3, 3});
  EXPECT_TRUE(throws_error([&] { (void)concat({a, b}, 1); }, {"[concat]", "[2, 3]", "[3, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)concat({a, Tensor::zeros(Shape{2, 3, 1})}, 0); }, {"[concat]"}));
  EXPECT_TRUE(throws_error([] { (void)concat({}, 0); }, {"[concat]"}));
  EXPECT_TRUE(throws_error([&] { (void)concat({a, a}, 2); }, {"[concat]", "[2, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)concat({a, Tensor::zeros(Shape{2, 3}, Dtype::f64)}, 0); },
                           {"[concat]", "float64"}));
}

// ------------------------------------------------------------------------------ slice, pad

std::vector<double> naive_slice(const Tensor& x, int axis, std::int64_t start, std::int64_t stop, Dims& out) {
  Dims in = test::dims_of(x);
  out = in;
  out[axis] = stop - start;
  std::vector<double> v = x.to_vector(), r(static_cast<std::size_t>(test::count(out)));
  for (std::int64_t i = 0; i < test::count(out); ++i) {
    Dims idx = test::unravel(i, out);
    idx[axis] += start;
    r[i] = v[test::ravel(idx, in)];
  }
  return r;
}

TEST(Slice, AlongEachAxis) {
  Tensor x = test::random_tensor({4, 5, 6}, 30);
  struct Range {
    std::int64_t start, stop;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (Range r : {Range{0, 1}, Range{1, 3}, Range{2, 4}, Range{0, 4}, Range{3, 3}}) {
      SCOPED_TRACE(::testing::Message() << "axis " << axis << " [" << r.start << ", " << r.stop << ")");
      Dims out;
      std::vector<double> want = naive_slice(x, axis, r.start, r.stop, out);
      Tensor y = slice(x, axis, r.start, r.stop);
      ASSERT_EQ(y.shape(), test::shape_of(out));
      EXPECT_EQ(y.to_vector(), want);
      EXPECT_FALSE(y.shares_storage(x));  // slice always copies
    }
  Dims out;
  EXPECT_EQ(slice(x, -1, 1, 5).to_vector(), naive_slice(x, 2, 1, 5, out));
}

TEST(Slice, Errors) {
  Tensor x = Tensor::zeros(Shape{4, 5});
  EXPECT_TRUE(throws_error([&] { (void)slice(x, 1, 2, 6); }, {"[slice]", "[4, 5]"}));
  EXPECT_TRUE(throws_error([&] { (void)slice(x, 1, -1, 2); }, {"[slice]"}));
  EXPECT_TRUE(throws_error([&] { (void)slice(x, 0, 3, 2); }, {"[slice]"}));
  EXPECT_TRUE(throws_error([&] { (void)slice(x, 2, 0, 1); }, {"[slice]", "[4, 5]"}));
}

TEST(Pad, MatchesNaive) {
  Tensor x = test::random_tensor({2, 3, 4}, 31);
  const Dims in{2, 3, 4};
  for (int axis = 0; axis < 3; ++axis)
    for (auto [before, after] : {std::pair<std::int64_t, std::int64_t>{1, 2}, {0, 3}, {2, 0}, {0, 0}}) {
      SCOPED_TRACE(::testing::Message() << "axis " << axis << " pad " << before << "," << after);
      Dims out = in;
      out[axis] += before + after;
      std::vector<double> v = x.to_vector(), want(static_cast<std::size_t>(test::count(out)));
      for (std::int64_t i = 0; i < test::count(out); ++i) {
        Dims idx = test::unravel(i, out);
        idx[axis] -= before;
        bool inside = idx[axis] >= 0 && idx[axis] < in[axis];
        want[i] = inside ? v[test::ravel(idx, in)] : -7.5;
      }
      Tensor y = pad(x, axis, before, after, -7.5);
      ASSERT_EQ(y.shape(), test::shape_of(out));
      EXPECT_EQ(y.to_vector(), want);
    }
  EXPECT_EQ(pad(x, -1, 1, 1).at({0, 0, 0}), 0.0);  // default value 0
}

TEST(Pad, IsTheAdjointOfSlice) {
  // <slice(x), y> == <x, pad(y)> for x of the padded size and y of the sliced size.
  const Dims in{3, 5, 4};
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE(axis);
    const std::int64_t before = 2, after = 1;
    Dims big = in;
    big[axis] += before + after;
    Tensor x = test::random_tensor(big, 32 + static_cast<std::uint64_t>(axis));
    Tensor y = test::random_tensor(in, 40 + static_cast<std::uint64_t>(axis));
    double lhs = test::dot(slice(x, axis, before, before + in[axis]), y);
    double rhs = test::dot(x, pad(y, axis, before, after));
    EXPECT_NEAR(lhs, rhs, 1e-12);
    EXPECT_GT(std::abs(lhs), 1e-3);  // not trivially zero
  }
}

TEST(Pad, Errors) {
  Tensor x = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { (void)pad(x, 1, -1, 0); }, {"[pad]", "[2, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)pad(x, 2, 1, 1); }, {"[pad]", "[2, 3]"}));
}

// -------------------------------------------------------------------- index_select / add

TEST(IndexSelect, WithRepeatsAlongEachAxis) {
  const Dims in{4, 5, 3};
  Tensor x = test::random_tensor(in, 50);
  std::vector<double> v = x.to_vector();
  const std::vector<std::vector<std::int64_t>> index_sets = {{2, 0, 2, 2, 1}, {3}, {}, {0, 0}};
  for (int axis = 0; axis < 3; ++axis)
    for (std::vector<std::int64_t> idx : index_sets) {
      for (auto& i : idx) i %= in[axis];
      SCOPED_TRACE(::testing::Message() << "axis " << axis << " with " << idx.size() << " indices");
      Dims out = in;
      out[axis] = static_cast<std::int64_t>(idx.size());
      std::vector<double> want(static_cast<std::size_t>(test::count(out)));
      for (std::int64_t i = 0; i < test::count(out); ++i) {
        Dims o = test::unravel(i, out);
        o[axis] = idx[o[axis]];
        want[i] = v[test::ravel(o, in)];
      }
      Tensor y = index_select(x, axis, idx);
      ASSERT_EQ(y.shape(), test::shape_of(out));
      EXPECT_EQ(y.to_vector(), want);
    }
}

TEST(IndexAdd, MatchesNaiveScatterWithRepeats) {
  const Dims shape{3, 4, 2};
  const std::vector<std::int64_t> idx{1, 3, 1, 0, 1};
  Dims src_dims{3, 5, 2};
  Tensor src = test::random_tensor(src_dims, 51);
  std::vector<double> s = src.to_vector(), want(static_cast<std::size_t>(test::count(shape)), 0.0);
  for (std::int64_t i = 0; i < test::count(src_dims); ++i) {
    Dims o = test::unravel(i, src_dims);
    o[1] = idx[o[1]];
    want[test::ravel(o, shape)] += s[i];
  }
  Tensor y = index_add(Shape{3, 4, 2}, 1, idx, src);
  EXPECT_EQ(y.shape(), (Shape{3, 4, 2}));
  test::expect_close(y.to_vector(), want, 1e-15);
}

TEST(IndexAdd, IsTheAdjointOfIndexSelect) {
  const Dims in{5, 4, 3};
  const std::vector<std::int64_t> idx{4, 1, 1, 0, 4, 4, 2};
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE(axis);
    std::vector<std::int64_t> ix = idx;
    for (auto& i : ix) i %= in[axis];
    Dims sel = in;
    sel[axis] = static_cast<std::int64_t>(ix.size());
    Tensor x = test::random_tensor(in, 60 + static_cast<std::uint64_t>(axis));
    Tensor y = test::random_tensor(sel, 70 + static_cast<std::uint64_t>(axis));
    double lhs = test::dot(index_select(x, axis, ix), y);
    double rhs = test::dot(x, index_add(x.shape(), axis, ix, y));
    EXPECT_NEAR(lhs, rhs, 1e-12);
    EXPECT_GT(std::abs(lhs), 1e-3);
  }
}

TEST(IndexSelectAndAdd, Errors) {
  Tensor x = Tensor::zeros(Shape{4, 3});
  EXPECT_TRUE(throws_error([&] { (void)index_select(x, 0, {0, 4}); }, {"[index_select]", "4", "[4, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)index_select(x, 1, {-1}); }, {"[index_select]", "-1"}));
  EXPECT_TRUE(throws_error([&] { (void)index_select(x, 2, {0}); }, {"[index_select]", "[4, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)index_add(Shape{4, 3}, 0, {0, 1}, Tensor::zeros(Shape{3, 3})); },
                           {"[index_add]", "[3, 3]", "[4, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)index_add(Shape{4, 3}, 0, {0, 4}, Tensor::zeros(Shape{2, 3})); },
                           {"[index_add]", "4"}));
}

}  // namespace
}  // namespace mograd
