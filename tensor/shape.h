#pragma once
// Shape: up to kMaxRank dimensions, stored inline (no allocation per tensor).
#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

namespace mograd {

inline constexpr int kMaxRank = 6;

class Shape {
 public:
  Shape() = default;
  Shape(std::initializer_list<std::int64_t> dims);
  explicit Shape(std::span<const std::int64_t> dims);

  int rank() const { return rank_; }
  std::int64_t numel() const;
  std::int64_t operator[](int axis) const { return dims_[axis]; }
  std::int64_t& operator[](int axis) { return dims_[axis]; }
  const std::int64_t* begin() const { return dims_.data(); }
  const std::int64_t* end() const { return dims_.data() + rank_; }
  std::vector<std::int64_t> vec() const { return {begin(), end()}; }

  // Row-major strides in elements.
  std::array<std::int64_t, kMaxRank> strides() const;
  // Product of the dimensions in [from, to).
  std::int64_t span_numel(int from, int to) const;

  // Maps a possibly negative axis into [0, rank); throws naming `op` when out of range.
  int axis(int a, const char* op) const;

  Shape with(int axis, std::int64_t size) const;
  Shape without(int axis) const;
  void push_back(std::int64_t d);

  std::string str() const;  // "[2, 3, 4]"
  friend bool operator==(const Shape& a, const Shape& b);

 private:
  std::array<std::int64_t, kMaxRank> dims_{};
  int rank_ = 0;
};

// The shape two operands broadcast to (numpy rules: align right, size-1 dims stretch).
// Throws "[op] cannot broadcast [..] with [..]" when they don't.
Shape broadcast_shapes(const Shape& a, const Shape& b, const char* op);

}  // namespace mograd
