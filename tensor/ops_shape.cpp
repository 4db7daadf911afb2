#include "tensor/ops_shape.h"

#include <algorithm>
#include <cstring>

#include "tensor/parallel.h"

namespace mograd {
namespace {

// Views x as [outer, n, inner] around `axis`.
struct AxisView {
  std::int64_t outer, n, inner;
  AxisView(const Shape& s, int axis) : outer(s.span_numel(0, axis)), n(s[axis]), inner(s.span_numel(axis + 1, s.rank())) {}
};

// For o in [0, count): copies `block` elements of `elem` bytes from src + o·src_step to
// dst + o·dst_step (steps in elements), blocks in parallel when there are enough elements
// (a U-Net's skip concat and its backward slices copy megabytes, which one thread of two
// would otherwise do alone).
void copy_blocks(char* dst, std::int64_t dst_step, const char* src, std::int64_t src_step, std::int64_t count,
                 std::int64_t block, std::size_t elem) {
  parallel_for(count, std::max<std::int64_t>(1, kParallelGrain / std::max<std::int64_t>(block, 1)), [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t o = b; o < e; ++o)
      std::memcpy(dst + o * dst_step * elem, src + o * src_step * elem, static_cast<std::size_t>(block) * elem);
  });
}

void check_permutation(const std::vector<int>& perm, int rank) {
  std::vector<bool> seen(static_cast<std::size_t>(rank), false);
  bool ok = static_cast<int>(perm.size()) == rank;
  for (int p : perm) {
    if (!ok || p < 0 || p >= rank || seen[p]) { ok = false; break; }
    seen[p] = true;
  }
  if (!ok) {
    std::string s;
    for (int p : perm) s += std::to_string(p) + " ";
    fail("[permute] ( {}) is not a permutation of {} axes", s, rank);
  }
}

}  // namespace

std::vector<int> inverse_permutation(const std::vector<int>& perm) {
  std::vector<int> inv(perm.size());
  for (std::size_t i = 0; i < perm.size(); ++i) inv[perm[i]] = static_cast<int>(i);
  return inv;
}

Tensor permute(const Tensor& x, const std::vector<int>& perm) {
  check_permutation(perm, x.rank());
  Shape out_shape;
  for (int p : perm) out_shape.push_back(x.shape()[p]);
  Tensor out = Tensor::empty(out_shape, x.dtype());
  if (x.numel() == 0) return out;
  auto in_strides = x.shape().strides();
  const int r = x.rank();
  // Source stride of each output axis; the last output axis is the inner loop.
  std::int64_t src_stride[kMaxRank];
  for (int i = 0; i < r; ++i) src_stride[i] = in_strides[perm[i]];
  std::size_t elem = dtype_size(x.dtype());
  std::int64_t inner = r ? out_shape[r - 1] : 1, rows = out.numel() / inner;
  std::int64_t inner_stride = r ? src_stride[r - 1] : 1;
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* src = x.data<T>();
    T* dst = out.data<T>();
    parallel_for(rows, std::max<std::int64_t>(1, kParallelGrain / inner), [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t row = b; row < e; ++row) {
        std::int64_t off = 0, rest = row;
        for (int d = r - 2; d >= 0; --d) {
          off += (rest % out_shape[d]) * src_stride[d];
          rest /= out_shape[d];
        }
        T* o = dst + row * inner;
        if (inner_stride == 1) std::memcpy(o, src + off, static_cast<std::size_t>(inner) * elem);
        else
          for (std::int64_t i = 0; i < inner; ++i) o[i] = src[off + i * inner_stride];
      }
    });
  });
  return out;
}

std::vector<int> transposition(const Shape& shape, int a, int b) {
  a = shape.axis(a, "transpose");
  b = shape.axis(b, "transpose");
  std::vector<int> perm(shape.rank());
  for (int i = 0; i < shape.rank(); ++i) perm[i] = i;
  std::swap(perm[a], perm[b]);
  return perm;
}

Tensor transpose(const Tensor& x, int a, int b) { return permute(x, transposition(x.shape(), a, b)); }

Tensor concat(const std::vector<Tensor>& parts, int axis_in) {
  if (parts.empty()) fail("[concat] nothing to concatenate");
  const Tensor& first = parts[0];
  int axis = first.shape().axis(axis_in, "concat");
  std::int64_t total = 0;
  for (const Tensor& p : parts) {
    check_same_dtype(first, p, "concat");
    bool ok = p.rank() == first.rank();
    for (int i = 0; ok && i < p.rank(); ++i) ok = i == axis || p.shape()[i] == first.shape()[i];
    if (!ok) fail("[concat] along axis {}: shapes {} and {} differ off that axis", axis, first.shape().str(), p.shape().str());
    total += p.shape()[axis];
  }
  Tensor out = Tensor::empty(first.shape().with(axis, total), first.dtype());
  AxisView ov(out.shape(), axis);
  std::size_t elem = dtype_size(first.dtype());
  char* dst = static_cast<char*>(out.raw());
  std::int64_t at = 0;
  for (const Tensor& p : parts) {
    std::int64_t block = p.shape()[axis] * ov.inner;  // elements per outer index
    copy_blocks(dst + at * ov.inner * elem, ov.n * ov.inner, static_cast<const char*>(p.raw()), block, ov.outer, block, elem);
    at += p.shape()[axis];
  }
  return out;
}

Tensor slice(const Tensor& x, int axis_in, std::int64_t start, std::int64_t stop) {
  int axis = x.shape().axis(axis_in, "slice");
  std::int64_t n = x.shape()[axis];
  if (start < 0 || stop < start || stop > n)
    fail("[slice] range [{}, {}) is outside axis {} of {}", start, stop, axis, x.shape().str());
  if (axis == 0) return x.narrow_rows(start, stop).clone();
  Tensor out = Tensor::empty(x.shape().with(axis, stop - start), x.dtype());
  AxisView v(x.shape(), axis);
  std::size_t elem = dtype_size(x.dtype());
  std::int64_t block = (stop - start) * v.inner;
  copy_blocks(static_cast<char*>(out.raw()), block, static_cast<const char*>(x.raw()) + start * v.inner * elem, v.n * v.inner,
              v.outer, block, elem);
  return out;
}

Tensor pad(const Tensor& x, int axis_in, std::int64_t before, std::int64_t after, double value) {
  int axis = x.shape().axis(axis_in, "pad");
  if (before < 0 || after < 0) fail("[pad] negative padding ({}, {}) on {}", before, after, x.shape().str());
  std::int64_t n = x.shape()[axis];
  Tensor out = Tensor::full(x.shape().with(axis, n + before + after), value, x.dtype());
  AxisView v(x.shape(), axis);
  std::size_t elem = dtype_size(x.dtype());
  std::int64_t block = n * v.inner, out_n = n + before + after;
  const char* src = static_cast<const char*>(x.raw());
  char* dst = static_cast<char*>(out.raw());
  for (std::int64_t o = 0; o < v.outer; ++o)
    std::memcpy(dst + (o * out_n + before) * v.inner * elem, src + o * block * elem, static_cast<std::size_t>(block) * elem);
  return out;
}

Tensor index_select(const Tensor& x, int axis_in, const std::vector<std::int64_t>& indices) {
  int axis = x.shape().axis(axis_in, "index_select");
  AxisView v(x.shape(), axis);
  for (std::int64_t i : indices)
    if (i < 0 || i >= v.n) fail("[index_select] index {} is outside axis {} of {}", i, axis, x.shape().str());
  std::int64_t k = static_cast<std::int64_t>(indices.size());
  Tensor out = Tensor::empty(x.shape().with(axis, k), x.dtype());
  std::size_t elem = dtype_size(x.dtype()), row = static_cast<std::size_t>(v.inner) * elem;
  const char* src = static_cast<const char*>(x.raw());
  char* dst = static_cast<char*>(out.raw());
  for (std::int64_t o = 0; o < v.outer; ++o)
    for (std::int64_t j = 0; j < k; ++j)
      std::memcpy(dst + (o * k + j) * row, src + (o * v.n + indices[j]) * row, row);
  return out;
}

Tensor index_add(const Shape& shape, int axis_in, const std::vector<std::int64_t>& indices, const Tensor& src) {
  int axis = shape.axis(axis_in, "index_add");
  std::int64_t k = static_cast<std::int64_t>(indices.size());
  if (!(src.shape() == shape.with(axis, k)))
    fail("[index_add] source {} does not match {} with {} indices on axis {}", src.shape().str(), shape.str(), k, axis);
  AxisView v(shape, axis);
  for (std::int64_t i : indices)
    if (i < 0 || i >= v.n) fail("[index_add] index {} is outside axis {} of {}", i, axis, shape.str());
  Tensor out = Tensor::zeros(shape, src.dtype());
  dispatch(src.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* s = src.data<T>();
    T* d = out.data<T>();
    // Repeated indices add up in index order: deterministic.
    for (std::int64_t o = 0; o < v.outer; ++o)
      for (std::int64_t j = 0; j < k; ++j) {
        T* drow = d + (o * v.n + indices[j]) * v.inner;
        const T* srow = s + (o * k + j) * v.inner;
        for (std::int64_t i = 0; i < v.inner; ++i) drow[i] += srow[i];
      }
  });
  return out;
}

}  // namespace mograd
