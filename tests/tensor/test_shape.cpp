#include "tensor/shape.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace mograd {
namespace {

using test::throws_error;

TEST(Shape, NumelIsTheProductOfDims) {
  EXPECT_EQ((Shape{2, 3, 4}).numel(), 24);
  EXPECT_EQ((Shape{7}).numel(), 7);
  EXPECT_EQ(Shape{}.numel(), 1);  // rank 0: a scalar
  EXPECT_EQ(Shape{}.rank(), 0);
  EXPECT_EQ((Shape{3, 0, 2}).numel(), 0);
  EXPECT_EQ((Shape{2, 3, 4}).rank(), 3);
}

TEST(Shape, StridesAreRowMajor) {
  const test::Dims dims{2, 3, 4, 5, 6};
  Shape s = test::shape_of(dims);
  auto strides = s.strides();
  for (std::size_t i = 0; i < dims.size(); ++i) {
    std::int64_t want = 1;
    for (std::size_t j = i + 1; j < dims.size(); ++j) want *= dims[j];
    EXPECT_EQ(strides[i], want) << "axis " << i;
  }
  EXPECT_EQ((Shape{9}).strides()[0], 1);
}

TEST(Shape, SpanNumel) {
  Shape s{2, 3, 4, 5};
  EXPECT_EQ(s.span_numel(0, 4), 120);
  EXPECT_EQ(s.span_numel(1, 3), 12);
  EXPECT_EQ(s.span_numel(2, 2), 1);
  EXPECT_EQ(s.span_numel(3, 4), 5);
}

TEST(Shape, AxisMapsNegativeAxes) {
  Shape s{2, 3, 4};
  for (int a = 0; a < 3; ++a) EXPECT_EQ(s.axis(a, "op"), a);
  EXPECT_EQ(s.axis(-1, "op"), 2);
  EXPECT_EQ(s.axis(-2, "op"), 1);
  EXPECT_EQ(s.axis(-3, "op"), 0);
}

TEST(Shape, AxisOutOfRangeNamesOpAndShape) {
  Shape s{2, 3, 4};
  EXPECT_TRUE(throws_error([&] { (void)s.axis(3, "frobnicate"); }, {"[frobnicate]", "[2, 3, 4]", "3"}));
  EXPECT_TRUE(throws_error([&] { (void)s.axis(-4, "frobnicate"); }, {"[frobnicate]", "[2, 3, 4]", "-4"}));
  EXPECT_TRUE(throws_error([&] { (void)Shape{}.axis(0, "sum"); }, {"[sum]", "[]"}));
}

TEST(Shape, WithWithoutPushBack) {
  Shape s{2, 3, 4};
  EXPECT_EQ(s.with(1, 7), (Shape{2, 7, 4}));
  EXPECT_EQ(s.without(0), (Shape{3, 4}));
  EXPECT_EQ(s.without(2), (Shape{2, 3}));
  EXPECT_EQ(s, (Shape{2, 3, 4}));  // with/without do not modify
  Shape t;
  t.push_back(5);
  t.push_back(1);
  EXPECT_EQ(t, (Shape{5, 1}));
  EXPECT_EQ(t.vec(), (std::vector<std::int64_t>{5, 1}));
}

TEST(Shape, EqualityAndStr) {
  EXPECT_EQ((Shape{2, 3}), (Shape{2, 3}));
  EXPECT_FALSE((Shape{2, 3}) == (Shape{3, 2}));
  EXPECT_FALSE((Shape{2}) == (Shape{2, 1}));
  EXPECT_FALSE(Shape{} == (Shape{1}));
  EXPECT_EQ((Shape{2, 3, 4}).str(), "[2, 3, 4]");
  EXPECT_EQ(Shape{}.str(), "[]");
}

TEST(Shape, ConstructionErrors) {
  EXPECT_TRUE(throws_error([] { Shape s{1, 2, 3, 4, 5, 6, 7}; (void)s; }, {"[shape]", "7"}));
  EXPECT_TRUE(throws_error([] { Shape s{2, -1}; (void)s; }, {"[shape]", "-1"}));
  Shape full{1, 1, 1, 1, 1, 1};
  EXPECT_TRUE(throws_error([&] { full.push_back(2); }, {"[shape]"}));
}

TEST(Shape, BroadcastShapes) {
  struct Case {
    Shape a, b, want;
  };
  const Case cases[] = {
      {{2, 3}, {2, 3}, {2, 3}},       {{2, 3}, {3}, {2, 3}},          {{3}, {2, 3}, {2, 3}},
      {{4, 1, 3}, {2, 1}, {4, 2, 3}}, {{}, {2, 3}, {2, 3}},           {{2, 3}, {}, {2, 3}},
      {{1}, {5}, {5}},                {{5, 1, 4}, {1, 3, 1}, {5, 3, 4}}, {{2, 0}, {2, 1}, {2, 0}},
      {{1, 1}, {1}, {1, 1}},          {{2, 1, 3, 1}, {4, 1, 5}, {2, 4, 3, 5}},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(broadcast_shapes(c.a, c.b, "t"), c.want) << c.a.str() << " with " << c.b.str();
    EXPECT_EQ(broadcast_shapes(c.b, c.a, "t"), c.want) << c.b.str() << " with " << c.a.str();
  }
}

TEST(Shape, BroadcastShapesErrorNamesOpAndBothShapes) {
  EXPECT_TRUE(throws_error([] { (void)broadcast_shapes(Shape{2, 3}, Shape{4}, "add"); }, {"[add]", "[2, 3]", "[4]"}));
  EXPECT_TRUE(throws_error([] { (void)broadcast_shapes(Shape{2, 3}, Shape{3, 3}, "mul"); }, {"[mul]", "[2, 3]", "[3, 3]"}));
  EXPECT_TRUE(throws_error([] { (void)broadcast_shapes(Shape{0}, Shape{2}, "sub"); }, {"[sub]", "[0]", "[2]"}));
}

}  // namespace
}  // namespace mograd
