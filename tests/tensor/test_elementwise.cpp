#include "tensor/ops_elementwise.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "test_util.h"

namespace mograd {
namespace {

using test::Dims;
using test::throws_error;

enum class Domain { signed_reals, positive, small_integers };

std::vector<double> values_in(Domain dom, std::size_t n, std::uint64_t seed) {
  std::vector<double> v;
  switch (dom) {
    case Domain::signed_reals:
      v = {0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -3.0};
      for (double x : test::random_values(n, seed, -3.0, 3.0)) v.push_back(x);
      break;
    case Domain::positive:
      v = {1.0, 0.5, 2.0, 1e-3};
      for (double x : test::random_values(n, seed, 0.01, 3.0)) v.push_back(x);
      break;
    case Domain::small_integers:  // ties on purpose, for comparisons and max/min
      for (double x : test::random_values(n, seed, -2.0, 3.0)) v.push_back(std::floor(x));
      break;
  }
  v.resize(n);
  return v;
}

Tensor tensor_in(Domain dom, const Dims& dims, std::uint64_t seed, Dtype dt = Dtype::f64) {
  return Tensor::from(values_in(dom, static_cast<std::size_t>(test::count(dims)), seed), test::shape_of(dims), dt);
}

// ---------------------------------------------------------------------------------- unary

struct UnaryCase {
  const char* name;
  std::function<Tensor(const Tensor&)> op;
  std::function<double(double)> ref;
  Domain domain;
};

std::vector<UnaryCase> unary_cases() {
  return {
      {"neg", [](const Tensor& x) { return neg(x); }, [](double x) { return -x; }, Domain::signed_reals},
      {"exp", [](const Tensor& x) { return exp(x); }, [](double x) { return std::exp(x); }, Domain::signed_reals},
      {"log", [](const Tensor& x) { return log(x); }, [](double x) { return std::log(x); }, Domain::positive},
      {"sqrt", [](const Tensor& x) { return sqrt(x); }, [](double x) { return std::sqrt(x); }, Domain::positive},
      {"abs", [](const Tensor& x) { return abs(x); }, [](double x) { return std::abs(x); }, Domain::signed_reals},
      {"sign", [](const Tensor& x) { return sign(x); }, [](double x) { return double((x > 0) - (x < 0)); },
       Domain::signed_reals},
      {"sigmoid", [](const Tensor& x) { return sigmoid(x); }, [](double x) { return 1.0 / (1.0 + std::exp(-x)); },
       Domain::signed_reals},
      {"tanh", [](const Tensor& x) { return tanh(x); }, [](double x) { return std::tanh(x); }, Domain::signed_reals},
      {"relu", [](const Tensor& x) { return relu(x); }, [](double x) { return x > 0 ? x : 0.0; }, Domain::signed_reals},
      {"square", [](const Tensor& x) { return square(x); }, [](double x) { return x * x; }, Domain::signed_reals},
      {"leaky_relu", [](const Tensor& x) { return leaky_relu(x, 0.1); }, [](double x) { return x > 0 ? x : 0.1 * x; },
       Domain::signed_reals},
      {"elu", [](const Tensor& x) { return elu(x, 0.7); }, [](double x) { return x > 0 ? x : 0.7 * std::expm1(x); },
       Domain::signed_reals},
      {"pow3", [](const Tensor& x) { return pow(x, 3.0); }, [](double x) { return std::pow(x, 3.0); },
       Domain::signed_reals},
      {"pow2", [](const Tensor& x) { return pow(x, 2.0); }, [](double x) { return x * x; }, Domain::signed_reals},
      {"pow_half", [](const Tensor& x) { return pow(x, 0.5); }, [](double x) { return std::pow(x, 0.5); },
       Domain::positive},
      {"pow_neg", [](const Tensor& x) { return pow(x, -1.5); }, [](double x) { return std::pow(x, -1.5); },
       Domain::positive},
      {"clamp", [](const Tensor& x) { return clamp(x, -0.5, 0.75); },
       [](double x) { return std::min(std::max(x, -0.5), 0.75); }, Domain::signed_reals},
      {"add_scalar", [](const Tensor& x) { return add_scalar(x, 1.25); }, [](double x) { return x + 1.25; },
       Domain::signed_reals},
      {"mul_scalar", [](const Tensor& x) { return mul_scalar(x, -3.0); }, [](double x) { return -3.0 * x; },
       Domain::signed_reals},
      {"gt_scalar", [](const Tensor& x) { return gt_scalar(x, 0.5); }, [](double x) { return x > 0.5 ? 1.0 : 0.0; },
       Domain::signed_reals},
      {"in_range", [](const Tensor& x) { return in_range(x, -1.0, 0.5); },
       [](double x) { return (x >= -1.0 && x <= 0.5) ? 1.0 : 0.0; }, Domain::signed_reals},
      {"positive_or", [](const Tensor& x) { return positive_or(x, 0.2); }, [](double x) { return x > 0 ? 1.0 : 0.2; },
       Domain::signed_reals},
  };
}

TEST(Unary, Float64MatchesStdMath) {
  for (const UnaryCase& c : unary_cases()) {
    SCOPED_TRACE(c.name);
    Tensor x = tensor_in(c.domain, {3, 37}, 11);
    Tensor y = c.op(x);
    EXPECT_EQ(y.shape(), x.shape());
    EXPECT_EQ(y.dtype(), Dtype::f64);
    std::vector<double> in = x.to_vector(), want(in.size());
    for (std::size_t i = 0; i < in.size(); ++i) want[i] = c.ref(in[i]);
    test::expect_close(y.to_vector(), want, 1e-14, c.name);
  }
}

TEST(Unary, Float32MatchesStdMath) {
  for (const UnaryCase& c : unary_cases()) {
    SCOPED_TRACE(c.name);
    Tensor x = tensor_in(c.domain, {101}, 12, Dtype::f32);
    Tensor y = c.op(x);
    EXPECT_EQ(y.dtype(), Dtype::f32);
    std::vector<double> in = x.to_vector(), want(in.size());
    for (std::size_t i = 0; i < in.size(); ++i) want[i] = c.ref(in[i]);
    test::expect_close(y.to_vector(), want, 2e-6, c.name);
  }
}

TEST(Unary, BoundaryValuesExactly) {
  Tensor x = Tensor::from({-1.0, 0.5, 0.0, -0.5, 0.75, 2.0}, Shape{6}, Dtype::f64);
  EXPECT_EQ(in_range(x, -1.0, 0.5).to_vector(), (std::vector<double>{1, 1, 1, 1, 0, 0}));
  EXPECT_EQ(gt_scalar(x, 0.5).to_vector(), (std::vector<double>{0, 0, 0, 0, 1, 1}));
  EXPECT_EQ(sign(x).to_vector(), (std::vector<double>{-1, 1, 0, -1, 1, 1}));
  EXPECT_EQ(relu(x).to_vector(), (std::vector<double>{0, 0.5, 0, 0, 0.75, 2}));
  EXPECT_EQ(positive_or(x, 0.25).to_vector(), (std::vector<double>{0.25, 1, 0.25, 0.25, 1, 1}));
  EXPECT_EQ(clamp(x, -0.5, 0.5).to_vector(), (std::vector<double>{-0.5, 0.5, 0, -0.5, 0.5, 0.5}));
}

TEST(Unary, ClampRejectsInvertedBounds) {
  EXPECT_TRUE(throws_error([] { (void)clamp(Tensor::zeros(Shape{2}), 1.0, -1.0); }, {"[clamp]"}));
}

TEST(Unary, LargeTensorTakesTheParallelPathCorrectly) {
  test::ThreadCount threads(2);
  const Dims dims{(1 << 17) + 3};
  Tensor x = tensor_in(Domain::signed_reals, dims, 13);
  std::vector<double> in = x.to_vector();
  std::vector<double> got_exp = exp(x).to_vector(), got_ls = leaky_relu(x, 0.3).to_vector();
  for (std::size_t i = 0; i < in.size(); ++i) {
    ASSERT_NEAR(got_exp[i], std::exp(in[i]), 1e-14 * std::exp(in[i])) << i;
    ASSERT_EQ(got_ls[i], in[i] > 0 ? in[i] : 0.3 * in[i]) << i;
  }
}

// --------------------------------------------------------------------------------- binary

struct BinaryCase {
  const char* name;
  Tensor (*op)(const Tensor&, const Tensor&);
  double (*ref)(double, double);
  Domain da, db;
};

const BinaryCase kBinary[] = {
    {"add", [](const Tensor& a, const Tensor& b) { return add(a, b); }, [](double a, double b) { return a + b; },
     Domain::signed_reals, Domain::signed_reals},
    {"sub", [](const Tensor& a, const Tensor& b) { return sub(a, b); }, [](double a, double b) { return a - b; },
     Domain::signed_reals, Domain::signed_reals},
    {"mul", [](const Tensor& a, const Tensor& b) { return mul(a, b); }, [](double a, double b) { return a * b; },
     Domain::signed_reals, Domain::signed_reals},
    {"div", [](const Tensor& a, const Tensor& b) { return div(a, b); }, [](double a, double b) { return a / b; },
     Domain::signed_reals, Domain::positive},
    {"pow", [](const Tensor& a, const Tensor& b) { return pow(a, b); }, [](double a, double b) { return std::pow(a, b); },
     Domain::positive, Domain::signed_reals},
    {"maximum", [](const Tensor& a, const Tensor& b) { return maximum(a, b); },
     [](double a, double b) { return std::max(a, b); }, Domain::small_integers, Domain::signed_reals},
    {"minimum", [](const Tensor& a, const Tensor& b) { return minimum(a, b); },
     [](double a, double b) { return std::min(a, b); }, Domain::small_integers, Domain::signed_reals},
    {"greater", [](const Tensor& a, const Tensor& b) { return greater(a, b); },
     [](double a, double b) { return a > b ? 1.0 : 0.0; }, Domain::small_integers, Domain::small_integers},
    {"equal", [](const Tensor& a, const Tensor& b) { return equal(a, b); },
     [](double a, double b) { return a == b ? 1.0 : 0.0; }, Domain::small_integers, Domain::small_integers},
};

// The value of a tensor with dims `td` at output multi-index `out` under numpy broadcasting.
double broadcast_at(const std::vector<double>& v, const Dims& td, const Dims& out) {
  std::size_t shift = out.size() - td.size();
  std::int64_t flat = 0;
  for (std::size_t j = 0; j < td.size(); ++j) flat = flat * td[j] + (td[j] == 1 ? 0 : out[j + shift]);
  return v[static_cast<std::size_t>(flat)];
}

std::vector<double> naive_binary(const Tensor& a, const Tensor& b, const Dims& out, double (*f)(double, double)) {
  std::vector<double> va = a.to_vector(), vb = b.to_vector(), r(static_cast<std::size_t>(test::count(out)));
  Dims da = test::dims_of(a), db = test::dims_of(b);
  for (std::int64_t i = 0; i < test::count(out); ++i) {
    Dims idx = test::unravel(i, out);
    r[static_cast<std::size_t>(i)] = f(broadcast_at(va, da, idx), broadcast_at(vb, db, idx));
  }
  return r;
}

struct ShapeCase {
  Dims a, b, out;
};

const ShapeCase kShapes[] = {
    {{3, 4}, {3, 4}, {3, 4}},              // same shape
    {{3, 4}, {}, {3, 4}},                  // scalar right
    {{}, {3, 4}, {3, 4}},                  // scalar left
    {{2, 3, 5}, {5}, {2, 3, 5}},           // [B, T, C] + [C]
    {{5}, {2, 3, 5}, {2, 3, 5}},           // [C] + [B, T, C]
    {{2, 1, 5}, {1, 3, 1}, {2, 3, 5}},     // [B, 1, C] * [1, T, 1]
    {{2, 3, 4}, {3, 1}, {2, 3, 4}},        // middle axis broadcast
    {{4, 1}, {1, 5}, {4, 5}},              // outer product
    {{1}, {3}, {3}},                       //
    {{2, 3}, {1, 1}, {2, 3}},              //
    {{2, 1, 3, 1}, {4, 1, 5}, {2, 4, 3, 5}},  // rank 4, alternating
    {{3, 1, 1}, {1, 1, 4}, {3, 1, 4}},     //
    {{1, 3, 1, 2}, {2, 3, 4, 1}, {2, 3, 4, 2}},
    {{0, 3}, {3}, {0, 3}},                 // empty
    {{}, {}, {}},                          // two scalars
};

std::string dims_str(const Dims& d) { return test::shape_of(d).str(); }

TEST(Binary, BroadcastingMatchesNaiveLoop) {
  for (const BinaryCase& op : kBinary)
    for (const ShapeCase& s : kShapes) {
      SCOPED_TRACE(std::string(op.name) + " " + dims_str(s.a) + " with " + dims_str(s.b));
      Tensor a = tensor_in(op.da, s.a, 21), b = tensor_in(op.db, s.b, 22);
      Tensor y = op.op(a, b);
      ASSERT_EQ(y.shape(), test::shape_of(s.out));
      EXPECT_EQ(y.dtype(), Dtype::f64);
      test::expect_close(y.to_vector(), naive_binary(a, b, s.out, op.ref), 1e-14);
    }
}

TEST(Binary, Float32Broadcasting) {
  for (const BinaryCase& op : kBinary) {
    SCOPED_TRACE(op.name);
    Tensor a = tensor_in(op.da, {2, 1, 5}, 23, Dtype::f32), b = tensor_in(op.db, {3, 1}, 24, Dtype::f32);
    Tensor y = op.op(a, b);
    EXPECT_EQ(y.dtype(), Dtype::f32);
    test::expect_close(y.to_vector(), naive_binary(a, b, {2, 3, 5}, op.ref), 1e-6);
  }
}

TEST(Binary, ComparisonsProduceTiesCorrectly) {
  Tensor a = Tensor::from({1, 2, 3}, Shape{3}), b = Tensor::from({2, 2, 2}, Shape{3});
  EXPECT_EQ(greater(a, b).to_vector(), (std::vector<double>{0, 0, 1}));
  EXPECT_EQ(equal(a, b).to_vector(), (std::vector<double>{0, 1, 0}));
  EXPECT_EQ(maximum(a, b).to_vector(), (std::vector<double>{2, 2, 3}));
  EXPECT_EQ(minimum(a, b).to_vector(), (std::vector<double>{1, 2, 2}));
}

TEST(Binary, LargeBroadcastsTakeTheParallelPathCorrectly) {
  test::ThreadCount threads(2);
  const ShapeCase large[] = {
      {{64, 33, 40}, {33, 1}, {64, 33, 40}},      // short rows, broadcast middle
      {{64, 33, 40}, {40}, {64, 33, 40}},         // bias add
      {{64, 1, 40}, {1, 33, 1}, {64, 33, 40}},    // both broadcast
      {{300, 250}, {300, 250}, {300, 250}},       // same shape: the contiguous fast path
      {{1, 70000}, {3, 1}, {3, 70000}},           // one long row per output row
  };
  for (const ShapeCase& s : large) {
    SCOPED_TRACE(dims_str(s.a) + " with " + dims_str(s.b));
    Tensor a = tensor_in(Domain::signed_reals, s.a, 31), b = tensor_in(Domain::signed_reals, s.b, 32);
    ASSERT_GT(test::count(s.out), 1 << 16);
    std::vector<double> want = naive_binary(a, b, s.out, [](double x, double y) { return x * y - y; });
    Tensor y = sub(mul(a, b), b);
    ASSERT_EQ(y.shape(), test::shape_of(s.out));
    std::vector<double> got = y.to_vector();
    std::size_t bad = 0;
    for (std::size_t i = 0; i < got.size(); ++i) bad += std::abs(got[i] - want[i]) > 1e-14 * (1 + std::abs(want[i]));
    EXPECT_EQ(bad, 0u);
  }
}

TEST(Binary, ShapeMismatchNamesOpAndBothShapes) {
  Tensor a = Tensor::zeros(Shape{2, 3}), b = Tensor::zeros(Shape{4});
  for (const BinaryCase& op : kBinary) {
    std::string tag = std::string("[") + op.name + "]";
    EXPECT_TRUE(throws_error([&] { (void)op.op(a, b); }, {tag, "[2, 3]", "[4]"})) << op.name;
  }
  EXPECT_TRUE(throws_error([] { (void)add(Tensor::zeros(Shape{2, 3, 4}), Tensor::zeros(Shape{3, 3})); },
                           {"[add]", "[2, 3, 4]", "[3, 3]"}));
}

TEST(Binary, DtypeMismatchThrows) {
  Tensor a = Tensor::zeros(Shape{2}), b = Tensor::zeros(Shape{2}, Dtype::f64);
  EXPECT_TRUE(throws_error([&] { (void)add(a, b); }, {"[add]", "float32", "float64"}));
  EXPECT_TRUE(throws_error([&] { (void)mul(a, Tensor::scalar(2, Dtype::f64)); }, {"[mul]"}));
}

// -------------------------------------------------------------------- where, broadcast_to

TEST(Where, SelectsOnNonzeroCondition) {
  Tensor cond = Tensor::from({0, 1, 2, -1, 0, 0.5}, Shape{2, 3}, Dtype::f64);
  Tensor a = test::random_tensor({2, 3}, 41), b = test::random_tensor({2, 3}, 42);
  std::vector<double> c = cond.to_vector(), va = a.to_vector(), vb = b.to_vector(), want(6);
  for (std::size_t i = 0; i < 6; ++i) want[i] = c[i] != 0.0 ? va[i] : vb[i];
  EXPECT_EQ(where(cond, a, b).to_vector(), want);
}

TEST(Where, LargeTensor) {
  test::ThreadCount threads(2);
  Tensor a = test::random_tensor({1 << 17}, 43), b = test::random_tensor({1 << 17}, 44);
  Tensor cond = gt_scalar(a, 0.0);
  std::vector<double> va = a.to_vector(), vb = b.to_vector(), got = where(cond, a, b).to_vector();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < va.size(); ++i) bad += got[i] != (va[i] > 0 ? va[i] : vb[i]);
  EXPECT_EQ(bad, 0u);
}

// The fused ELU backward against its definition: g where x > 0, else g·alpha·eˣ; in
// float64 exactly per branch up to the rounding of y + alpha, and on the parallel path.
TEST(EluBackward, MatchesTheDerivative) {
  test::ThreadCount threads(2);
  const double alpha = 0.7;
  for (std::int64_t n : {std::int64_t{37}, std::int64_t{(1 << 17) + 5}}) {
    Tensor x = tensor_in(Domain::signed_reals, {n}, 45), g = test::random_tensor({n}, 46);
    std::vector<double> vx = x.to_vector(), vg = g.to_vector(), got = elu_backward(x, elu(x, alpha), g, alpha).to_vector();
    std::size_t bad = 0;
    for (std::size_t i = 0; i < vx.size(); ++i) {
      const double want = vx[i] > 0 ? vg[i] : vg[i] * alpha * std::exp(vx[i]);
      bad += !(std::abs(got[i] - want) <= 1e-15 * (1.0 + std::abs(want)));
    }
    EXPECT_EQ(bad, 0u) << n;
  }
}

TEST(EluBackward, Float32MatchesFloat64) {
  Tensor x = tensor_in(Domain::signed_reals, {3, 41}, 47), g = test::random_tensor({3, 41}, 48);
  Tensor x32 = x.to(Dtype::f32), g32 = g.to(Dtype::f32);
  std::vector<double> want = elu_backward(x, elu(x, 1.0), g, 1.0).to_vector();
  std::vector<double> got = elu_backward(x32, elu(x32, 1.0), g32, 1.0).to_vector();
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(got[i], want[i], 1e-6 * (1.0 + std::abs(want[i]))) << i;
}

TEST(EluBackward, Errors) {
  Tensor a = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { (void)elu_backward(a, a, Tensor::zeros(Shape{3}), 1.0); }, {"[elu_backward]", "[2, 3]", "[3]"}));
}

TEST(Where, Errors) {
  Tensor c = Tensor::zeros(Shape{2, 3}), a = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { (void)where(c, a, Tensor::zeros(Shape{3})); }, {"[where]", "[2, 3]", "[3]"}));
  EXPECT_TRUE(throws_error([&] { (void)where(Tensor::zeros(Shape{3, 2}), a, a); }, {"[where]", "[3, 2]"}));
  EXPECT_TRUE(throws_error([&] { (void)where(c, a, Tensor::zeros(Shape{2, 3}, Dtype::f64)); }, {"[where]", "float64"}));
}

TEST(BroadcastTo, MatchesNaiveBroadcast) {
  const ShapeCase cases[] = {
      {{3, 1}, {}, {2, 3, 4}}, {{4}, {}, {2, 3, 4}}, {{}, {}, {2, 2}}, {{1, 3, 1}, {}, {2, 3, 5}}};
  for (const ShapeCase& s : cases) {
    SCOPED_TRACE(dims_str(s.a) + " to " + dims_str(s.out));
    Tensor x = test::random_tensor(s.a, 51);
    Tensor y = broadcast_to(x, test::shape_of(s.out));
    ASSERT_EQ(y.shape(), test::shape_of(s.out));
    std::vector<double> v = x.to_vector(), got = y.to_vector();
    for (std::int64_t i = 0; i < test::count(s.out); ++i)
      EXPECT_EQ(got[i], broadcast_at(v, s.a, test::unravel(i, s.out))) << i;
  }
}

TEST(BroadcastTo, SameShapeIsACopy) {
  Tensor x = test::random_tensor({2, 3}, 52);
  Tensor y = broadcast_to(x, Shape{2, 3});
  EXPECT_FALSE(y.shares_storage(x));
  EXPECT_EQ(y.to_vector(), x.to_vector());
}

TEST(BroadcastTo, Errors) {
  Tensor x = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { (void)broadcast_to(x, Shape{4, 3}); }, {"[broadcast_to]", "[2, 3]", "[4, 3]"}));
  // [2, 3] and [1, 3] are compatible, but [2, 3] cannot shrink to [1, 3].
  EXPECT_TRUE(throws_error([&] { (void)broadcast_to(x, Shape{1, 3}); }, {"[broadcast_to]", "[2, 3]", "[1, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)broadcast_to(x, Shape{3}); }, {"[broadcast_to]"}));
}

// ------------------------------------------------------------------------------- in place

TEST(InPlace, FillAndScaleActOnSharedBuffer) {
  Tensor x = test::random_tensor({2, 3}, 61);
  Tensor alias = x.reshape({6});
  std::vector<double> before = x.to_vector();
  scale_(alias, -2.0);
  std::vector<double> after = x.to_vector();
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(after[i], -2.0 * before[i]);
  fill_(x, 3.5);
  EXPECT_EQ(alias.to_vector(), std::vector<double>(6, 3.5));
}

TEST(InPlace, AddSameShapeAndBroadcast) {
  Tensor x = test::random_tensor({2, 3}, 62), y = test::random_tensor({2, 3}, 63), bias = test::random_tensor({3}, 64);
  std::vector<double> vx = x.to_vector(), vy = y.to_vector(), vb = bias.to_vector();
  add_(x, y);
  std::vector<double> got = x.to_vector();
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(got[i], vx[i] + vy[i]);
  add_(x, bias);
  std::vector<double> got2 = x.to_vector();
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(got2[i], got[i] + vb[i % 3]);
  EXPECT_EQ(x.shape(), (Shape{2, 3}));
}

TEST(InPlace, AddIntoAViewOnlyTouchesItsRows) {
  Tensor parent = Tensor::zeros(Shape{4, 2}, Dtype::f64);
  Tensor rows = parent.narrow_rows(1, 3);
  add_(rows, Tensor::from({1, 2}, Shape{2}, Dtype::f64));
  EXPECT_EQ(parent.to_vector(), (std::vector<double>{0, 0, 1, 2, 1, 2, 0, 0}));
  axpy_(rows, 2.0, Tensor::ones(Shape{2, 2}, Dtype::f64));
  EXPECT_EQ(parent.to_vector(), (std::vector<double>{0, 0, 3, 4, 3, 4, 0, 0}));
}

TEST(InPlace, AxpyMatchesNaiveOnLargeTensor) {
  test::ThreadCount threads(2);
  Tensor x = test::random_tensor({1 << 17}, 65), y = test::random_tensor({1 << 17}, 66);
  std::vector<double> vx = x.to_vector(), vy = y.to_vector();
  axpy_(x, -0.75, y);
  std::vector<double> got = x.to_vector();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < got.size(); ++i) bad += std::abs(got[i] - (vx[i] - 0.75 * vy[i])) > 1e-15;
  EXPECT_EQ(bad, 0u);
}

TEST(InPlace, Errors) {
  Tensor x = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { axpy_(x, 1.0, Tensor::zeros(Shape{3})); }, {"[axpy_]", "[2, 3]", "[3]"}));
  EXPECT_TRUE(throws_error([&] { axpy_(x, 1.0, Tensor::zeros(Shape{2, 3}, Dtype::f64)); }, {"[axpy_]", "float64"}));
  EXPECT_TRUE(throws_error([&] { add_(x, Tensor::zeros(Shape{4})); }, {"[add_]", "[2, 3]", "[4]"}));
  // y may broadcast to x, never x to y: the error names add_ and both shapes, and x is untouched.
  Tensor small = Tensor::from({1, 2, 3}, Shape{3});
  EXPECT_TRUE(throws_error([&] { add_(small, Tensor::ones(Shape{2, 3})); }, {"[add_]", "[3]", "[2, 3]"}));
  EXPECT_EQ(small.to_vector(), (std::vector<double>{1, 2, 3}));
}

// ------------------------------------------------------------------------------ utilities

TEST(Utilities, AllFinite) {
  EXPECT_TRUE(all_finite(test::random_tensor({10}, 71)));
  Tensor x = Tensor::zeros(Shape{10}, Dtype::f64);
  x.data<double>()[7] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(all_finite(x));
  Tensor y = Tensor::zeros(Shape{10});
  y.data<float>()[9] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(all_finite(y));
  EXPECT_TRUE(all_finite(Tensor::zeros(Shape{0})));
}

TEST(Utilities, MaxAbsDiff) {
  Tensor a = test::random_tensor({5, 7}, 72), b = test::random_tensor({5, 7}, 73);
  std::vector<double> va = a.to_vector(), vb = b.to_vector();
  double want = 0;
  for (std::size_t i = 0; i < va.size(); ++i) want = std::max(want, std::abs(va[i] - vb[i]));
  EXPECT_EQ(max_abs_diff(a, b), want);
  EXPECT_EQ(max_abs_diff(a, a), 0.0);
  EXPECT_TRUE(throws_error([&] { (void)max_abs_diff(a, Tensor::zeros(Shape{35}, Dtype::f64)); }, {"[max_abs_diff]"}));
}

}  // namespace
}  // namespace mograd
