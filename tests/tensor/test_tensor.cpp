#include "tensor/tensor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"

namespace mograd {
namespace {

using test::throws_error;

class TensorFactories : public ::testing::TestWithParam<Dtype> {};

TEST_P(TensorFactories, ZerosOnesFull) {
  const Dtype dt = GetParam();
  Tensor z = Tensor::zeros(Shape{2, 3}, dt), o = Tensor::ones(Shape{2, 3}, dt), f = Tensor::full(Shape{4}, -2.5, dt);
  EXPECT_EQ(z.dtype(), dt);
  EXPECT_EQ(z.shape(), (Shape{2, 3}));
  EXPECT_EQ(z.to_vector(), std::vector<double>(6, 0.0));
  EXPECT_EQ(o.to_vector(), std::vector<double>(6, 1.0));
  EXPECT_EQ(f.to_vector(), std::vector<double>(4, -2.5));
  EXPECT_EQ(z.nbytes(), 6 * dtype_size(dt));
  EXPECT_TRUE(z.defined());
}

TEST_P(TensorFactories, ScalarArangeFrom) {
  const Dtype dt = GetParam();
  Tensor s = Tensor::scalar(4.25, dt);
  EXPECT_EQ(s.rank(), 0);
  EXPECT_EQ(s.numel(), 1);
  EXPECT_EQ(s.item(), 4.25);

  Tensor a = Tensor::arange(5, dt);
  EXPECT_EQ(a.shape(), (Shape{5}));
  EXPECT_EQ(a.to_vector(), (std::vector<double>{0, 1, 2, 3, 4}));

  Tensor f = Tensor::from({1, 2, 3, 4, 5, 6}, Shape{2, 3}, dt);
  EXPECT_EQ(f.to_vector(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(f.at({1, 0}), 4.0);
  EXPECT_EQ(f.at({0, 2}), 3.0);
  EXPECT_EQ(f.size(0), 2);
  EXPECT_EQ(f.size(-1), 3);
}

INSTANTIATE_TEST_SUITE_P(BothDtypes, TensorFactories, ::testing::Values(Dtype::f32, Dtype::f64),
                         [](const auto& info) { return std::string(dtype_name(info.param)); });

TEST(Tensor, FromRejectsWrongValueCount) {
  EXPECT_TRUE(throws_error([] { (void)Tensor::from({1, 2, 3}, Shape{2, 2}); }, {"[tensor]", "3", "[2, 2]"}));
}

TEST(Tensor, EmptyHasShapeAndDtype) {
  Tensor e = Tensor::empty(Shape{3, 5}, Dtype::f64);
  EXPECT_EQ(e.numel(), 15);
  EXPECT_EQ(e.dtype(), Dtype::f64);
  EXPECT_EQ(e.nbytes(), 15u * 8u);
  Tensor zero = Tensor::zeros(Shape{0, 4});
  EXPECT_EQ(zero.numel(), 0);
  EXPECT_TRUE(zero.to_vector().empty());
}

TEST(Tensor, UndefinedTensor) {
  Tensor t;
  EXPECT_FALSE(t.defined());
  EXPECT_TRUE(throws_error([&] { (void)t.raw(); }, {"[tensor]", "undefined"}));
  EXPECT_EQ(t.str(), "Tensor(undefined)");
}

TEST(Tensor, ReshapeIsAViewSharingStorage) {
  Tensor x = Tensor::arange(24, Dtype::f64).reshape({2, 3, 4});
  Tensor y = x.reshape({6, 4});
  EXPECT_EQ(y.shape(), (Shape{6, 4}));
  EXPECT_TRUE(y.shares_storage(x));
  EXPECT_EQ(y.data<double>(), x.data<double>());
  y.data<double>()[5] = 100.0;  // row 1, column 1 of y = element [0, 1, 1] of x
  EXPECT_EQ(x.at({0, 1, 1}), 100.0);
  EXPECT_EQ(y.at({5, 3}), 23.0);
}

TEST(Tensor, ReshapeInfersMinusOne) {
  Tensor x = Tensor::zeros(Shape{2, 3, 4});
  EXPECT_EQ(x.reshape({-1, 4}).shape(), (Shape{6, 4}));
  EXPECT_EQ(x.reshape({2, -1}).shape(), (Shape{2, 12}));
  EXPECT_EQ(x.reshape({-1}).shape(), (Shape{24}));
  EXPECT_EQ(x.reshape({3, -1, 2}).shape(), (Shape{3, 4, 2}));
  EXPECT_EQ(Tensor::scalar(1.0).reshape({-1}).shape(), (Shape{1}));
}

TEST(Tensor, ReshapeErrors) {
  Tensor x = Tensor::zeros(Shape{2, 3, 4});
  EXPECT_TRUE(throws_error([&] { (void)x.reshape({-1, -1}); }, {"[reshape]", "[2, 3, 4]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.reshape({5, -1}); }, {"[reshape]", "[2, 3, 4]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.reshape({5, 5}); }, {"[reshape]", "[2, 3, 4]", "[5, 5]"}));
}

TEST(Tensor, NarrowRowsIsAnOffsetView) {
  Tensor x = Tensor::arange(12, Dtype::f32).reshape({4, 3});
  Tensor v = x.narrow_rows(1, 3);
  EXPECT_EQ(v.shape(), (Shape{2, 3}));
  EXPECT_TRUE(v.shares_storage(x));
  EXPECT_EQ(v.to_vector(), (std::vector<double>{3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(v.data<float>(), x.data<float>() + 3);
  v.data<float>()[0] = -1.0f;
  EXPECT_EQ(x.at({1, 0}), -1.0);
  // A view of a view, and a reshape of a view, keep the accumulated offset.
  Tensor w = v.narrow_rows(1, 2);
  EXPECT_EQ(w.to_vector(), (std::vector<double>{6, 7, 8}));
  EXPECT_EQ(v.reshape({-1}).at({4}), 7.0);
  EXPECT_EQ(x.narrow_rows(2, 2).numel(), 0);
  // clone and to() of a view read from its offset, not from the buffer's start
  EXPECT_EQ(w.clone().to_vector(), (std::vector<double>{6, 7, 8}));
  EXPECT_EQ(w.to(Dtype::f64).to_vector(), (std::vector<double>{6, 7, 8}));
}

TEST(Tensor, NarrowRowsErrors) {
  Tensor x = Tensor::zeros(Shape{4, 3});
  EXPECT_TRUE(throws_error([&] { (void)x.narrow_rows(2, 5); }, {"[narrow_rows]", "[4, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.narrow_rows(-1, 2); }, {"[narrow_rows]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.narrow_rows(3, 2); }, {"[narrow_rows]"}));
  EXPECT_TRUE(throws_error([] { (void)Tensor::scalar(1).narrow_rows(0, 1); }, {"[narrow_rows]", "[]"}));
}

TEST(Tensor, CloneIsIndependent) {
  Tensor x = Tensor::from({1, 2, 3}, Shape{3}, Dtype::f64);
  Tensor c = x.clone();
  EXPECT_FALSE(c.shares_storage(x));
  EXPECT_EQ(c.shape(), x.shape());
  EXPECT_EQ(c.dtype(), x.dtype());
  c.data<double>()[0] = 9.0;
  EXPECT_EQ(x.at({0}), 1.0);
  x.data<double>()[2] = 7.0;
  EXPECT_EQ(c.at({2}), 3.0);
  // A shallow copy, by contrast, shares.
  Tensor s = x;
  EXPECT_TRUE(s.shares_storage(x));
}

TEST(Tensor, ToConvertsDtype) {
  Tensor d = Tensor::from({1.0 / 3.0, -2.5, 1e10}, Shape{3}, Dtype::f64);
  Tensor f = d.to(Dtype::f32);
  EXPECT_EQ(f.dtype(), Dtype::f32);
  EXPECT_EQ(f.shape(), d.shape());
  const float* p = f.data<float>();
  EXPECT_EQ(p[0], static_cast<float>(1.0 / 3.0));
  EXPECT_EQ(p[1], -2.5f);
  EXPECT_EQ(p[2], 1e10f);
  Tensor back = f.to(Dtype::f64);
  EXPECT_EQ(back.data<double>()[0], static_cast<double>(static_cast<float>(1.0 / 3.0)));
  // Same dtype: a copy, not a view.
  Tensor same = d.to(Dtype::f64);
  EXPECT_FALSE(same.shares_storage(d));
  EXPECT_EQ(same.to_vector(), d.to_vector());
}

TEST(Tensor, CopyFrom) {
  Tensor parent = Tensor::zeros(Shape{3, 2});
  Tensor row = parent.narrow_rows(1, 2);
  row.copy_from(Tensor::from({5, 6}, Shape{1, 2}));
  EXPECT_EQ(parent.to_vector(), (std::vector<double>{0, 0, 5, 6, 0, 0}));
  EXPECT_TRUE(throws_error([&] { row.copy_from(Tensor::zeros(Shape{2})); }, {"[copy_from]", "[1, 2]", "[2]"}));
  EXPECT_TRUE(throws_error([&] { row.copy_from(Tensor::zeros(Shape{1, 2}, Dtype::f64)); },
                           {"[copy_from]", "float32", "float64"}));
}

TEST(Tensor, ItemAndAtErrors) {
  Tensor x = Tensor::zeros(Shape{2, 3});
  EXPECT_TRUE(throws_error([&] { (void)x.item(); }, {"[item]", "[2, 3]", "6"}));
  EXPECT_EQ(Tensor::ones(Shape{1, 1}).item(), 1.0);  // one element of any rank is fine
  EXPECT_TRUE(throws_error([&] { (void)x.at({1}); }, {"[at]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.at({0, 3}); }, {"[at]", "[2, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.at({2, 0}); }, {"[at]", "[2, 3]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.at({-1, 0}); }, {"[at]"}));
  EXPECT_TRUE(throws_error([&] { (void)x.size(2); }, {"[size]", "[2, 3]"}));
}

TEST(Tensor, AtMatchesRowMajorIndex) {
  const test::Dims dims{2, 3, 4};
  Tensor x = test::random_tensor(dims, 1);
  std::vector<double> v = x.to_vector();
  for (std::int64_t i = 0; i < 2; ++i)
    for (std::int64_t j = 0; j < 3; ++j)
      for (std::int64_t k = 0; k < 4; ++k) EXPECT_EQ(x.at({i, j, k}), v[(i * 3 + j) * 4 + k]);
}

TEST(Tensor, DtypeMismatchAccessThrows) {
  Tensor f = Tensor::zeros(Shape{2});
  const Tensor d = Tensor::zeros(Shape{2}, Dtype::f64);
  EXPECT_TRUE(throws_error([&] { (void)f.data<double>(); }, {"[tensor]", "float32", "float64"}));
  EXPECT_TRUE(throws_error([&] { (void)d.data<float>(); }, {"[tensor]", "float64", "float32"}));
  EXPECT_NO_THROW((void)f.data<float>());
  EXPECT_NO_THROW((void)d.data<double>());
}

TEST(Tensor, Str) {
  EXPECT_EQ(Tensor::from({1, 2}, Shape{2}).str(), "Tensor[2] float32 {1, 2}");
  std::string longer = Tensor::zeros(Shape{20}, Dtype::f64).str();
  EXPECT_NE(longer.find("float64"), std::string::npos);
  EXPECT_NE(longer.find("..."), std::string::npos);
}

}  // namespace
}  // namespace mograd
