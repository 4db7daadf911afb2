#include "tensor/shape.h"

#include <fmt/format.h>

#include "tensor/error.h"

namespace mograd {

Shape::Shape(std::initializer_list<std::int64_t> dims) : Shape(std::span(dims.begin(), dims.size())) {}

Shape::Shape(std::span<const std::int64_t> dims) {
  if (dims.size() > kMaxRank) fail("[shape] rank {} exceeds the maximum of {}", dims.size(), kMaxRank);
  for (std::int64_t d : dims) {
    if (d < 0) fail("[shape] negative dimension {}", d);
    dims_[rank_++] = d;
  }
}

std::int64_t Shape::numel() const { return span_numel(0, rank_); }

std::int64_t Shape::span_numel(int from, int to) const {
  std::int64_t n = 1;
  for (int i = from; i < to; ++i) n *= dims_[i];
  return n;
}

std::array<std::int64_t, kMaxRank> Shape::strides() const {
  std::array<std::int64_t, kMaxRank> s{};
  std::int64_t acc = 1;
  for (int i = rank_ - 1; i >= 0; --i) {
    s[i] = acc;
    acc *= dims_[i];
  }
  return s;
}

int Shape::axis(int a, const char* op) const {
  int r = a < 0 ? a + rank_ : a;
  if (r < 0 || r >= rank_) fail("[{}] axis {} is out of range for shape {}", op, a, str());
  return r;
}

Shape Shape::with(int axis, std::int64_t size) const {
  Shape s = *this;
  s.dims_[axis] = size;
  return s;
}

Shape Shape::without(int axis) const {
  Shape s;
  for (int i = 0; i < rank_; ++i)
    if (i != axis) s.dims_[s.rank_++] = dims_[i];
  return s;
}

void Shape::push_back(std::int64_t d) {
  if (rank_ == kMaxRank) fail("[shape] rank would exceed the maximum of {}", kMaxRank);
  dims_[rank_++] = d;
}

std::string Shape::str() const { return fmt::format("[{}]", fmt::join(begin(), end(), ", ")); }

bool operator==(const Shape& a, const Shape& b) {
  if (a.rank_ != b.rank_) return false;
  for (int i = 0; i < a.rank_; ++i)
    if (a.dims_[i] != b.dims_[i]) return false;
  return true;
}

Shape broadcast_shapes(const Shape& a, const Shape& b, const char* op) {
  int rank = std::max(a.rank(), b.rank());
  Shape out;
  for (int i = 0; i < rank; ++i) {
    int ia = i - (rank - a.rank()), ib = i - (rank - b.rank());
    std::int64_t da = ia >= 0 ? a[ia] : 1, db = ib >= 0 ? b[ib] : 1;
    if (da != db && da != 1 && db != 1) fail("[{}] cannot broadcast {} with {}", op, a.str(), b.str());
    out.push_back(da == 1 ? db : da);
  }
  return out;
}

}  // namespace mograd
