#include "tensor/ops_reduce.h"

#include <algorithm>
#include <limits>

#include "tensor/eigen_map.h"
#include "tensor/ops_elementwise.h"
#include "tensor/parallel.h"

namespace mograd {
namespace {

enum class Reduce { sum, max };

// Normalised, sorted, unique axes.
std::vector<int> normalise(const Shape& s, std::vector<int> axes, const char* op) {
  for (int& a : axes) a = s.axis(a, op);
  std::sort(axes.begin(), axes.end());
  axes.erase(std::unique(axes.begin(), axes.end()), axes.end());
  return axes;
}

// Reduces the middle axis of x viewed as [outer, n, inner].
template <class T> void reduce_middle(const T* x, T* out, std::int64_t outer, std::int64_t n, std::int64_t inner, Reduce op) {
  // Fixed-size blocks of the reduced axis keep the summation order independent of threads.
  if (inner == 1) {
    parallel_for(outer, std::max<std::int64_t>(1, kParallelGrain / std::max<std::int64_t>(n, 1)), [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t o = b; o < e; ++o) {
        ConstSegment<T> row(x + o * n, n);
        out[o] = op == Reduce::sum ? row.sum() : (n ? row.maxCoeff() : -std::numeric_limits<T>::infinity());
      }
    });
    return;
  }
  parallel_for(outer * inner, kParallelGrain / std::max<std::int64_t>(n, 1) + 1, [&](std::int64_t b, std::int64_t e) {
    // Work in whole [outer] slabs and column ranges inside them.
    for (std::int64_t idx = b; idx < e;) {
      std::int64_t o = idx / inner, c0 = idx % inner, c1 = std::min(inner, c0 + (e - idx));
      Segment<T> acc(out + o * inner + c0, c1 - c0);
      const T* base = x + o * n * inner;
      if (n == 0) acc = op == Reduce::sum ? T(0) : -std::numeric_limits<T>::infinity();
      else acc = ConstSegment<T>(base + c0, c1 - c0);
      for (std::int64_t r = 1; r < n; ++r) {
        ConstSegment<T> row(base + r * inner + c0, c1 - c0);
        if (op == Reduce::sum) acc += row;
        else acc = acc.max(row);
      }
      idx += c1 - c0;
    }
  });
}

// Full reduction of a long vector: fixed chunks in parallel, partials added in order.
template <class T> T reduce_all(const T* x, std::int64_t n, Reduce op) {
  constexpr std::int64_t kChunk = 1 << 14;
  std::int64_t chunks = (n + kChunk - 1) / kChunk;
  if (chunks <= 1) {
    ConstSegment<T> v(x, n);
    return op == Reduce::sum ? v.sum() : (n ? v.maxCoeff() : -std::numeric_limits<T>::infinity());
  }
  std::vector<T> partial(static_cast<std::size_t>(chunks));
  parallel_for(chunks, 2, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t c = b; c < e; ++c) {
      std::int64_t s = c * kChunk, len = std::min(kChunk, n - s);
      ConstSegment<T> v(x + s, len);
      partial[c] = op == Reduce::sum ? v.sum() : v.maxCoeff();
    }
  });
  T acc = partial[0];
  for (std::int64_t c = 1; c < chunks; ++c) acc = op == Reduce::sum ? acc + partial[c] : std::max(acc, partial[c]);
  return acc;
}

Tensor reduce(const Tensor& x, std::vector<int> axes, bool keepdim, Reduce op, const char* name) {
  axes = normalise(x.shape(), axes, name);
  Shape out_shape = reduced_shape(x.shape(), axes, keepdim, name);
  if (axes.empty()) return x.clone();
  Tensor cur = x;
  Shape cur_shape = x.shape();
  // Reduce contiguous runs of axes in one pass; the last pass writes the result.
  for (int i = static_cast<int>(axes.size()) - 1; i >= 0;) {
    int hi = axes[i], lo = hi;
    while (i > 0 && axes[i - 1] == lo - 1) lo = axes[--i];
    --i;
    std::int64_t outer = cur_shape.span_numel(0, lo), n = cur_shape.span_numel(lo, hi + 1),
                 inner = cur_shape.span_numel(hi + 1, cur_shape.rank());
    Shape next = cur_shape;
    for (int a = lo; a <= hi; ++a) next[a] = 1;
    Tensor out = Tensor::empty(next, x.dtype());
    dispatch(x.dtype(), [&](auto tag) {
      using T = decltype(tag);
      if (outer == 1 && inner == 1) out.data<T>()[0] = reduce_all(cur.data<T>(), n, op);
      else reduce_middle(cur.data<T>(), out.data<T>(), outer, n, inner, op);
    });
    cur = out;
    cur_shape = next;
  }
  return cur.reshape(out_shape);
}

}  // namespace

Shape reduced_shape(const Shape& s, const std::vector<int>& axes_in, bool keepdim, const char* op) {
  std::vector<int> axes = normalise(s, axes_in, op);
  Shape out;
  for (int i = 0; i < s.rank(); ++i) {
    bool reduced = std::binary_search(axes.begin(), axes.end(), i);
    if (!reduced) out.push_back(s[i]);
    else if (keepdim) out.push_back(1);
  }
  return out;
}

Tensor sum(const Tensor& x, std::vector<int> axes, bool keepdim) { return reduce(x, std::move(axes), keepdim, Reduce::sum, "sum"); }

Tensor max(const Tensor& x, std::vector<int> axes, bool keepdim) {
  for (int a : axes)
    if (x.shape()[x.shape().axis(a, "max")] == 0) fail("[max] cannot reduce the empty axis {} of {}", a, x.shape().str());
  return reduce(x, std::move(axes), keepdim, Reduce::max, "max");
}

Tensor mean(const Tensor& x, std::vector<int> axes, bool keepdim) {
  std::vector<int> norm = normalise(x.shape(), axes, "mean");
  std::int64_t count = 1;
  for (int a : norm) count *= x.shape()[a];
  Tensor s = reduce(x, norm, keepdim, Reduce::sum, "mean");
  scale_(s, 1.0 / static_cast<double>(count));
  return s;
}

Tensor sum_all(const Tensor& x) {
  std::vector<int> all(x.rank());
  for (int i = 0; i < x.rank(); ++i) all[i] = i;
  return x.rank() == 0 ? x.clone() : sum(x, all);
}

Tensor mean_all(const Tensor& x) {
  Tensor s = sum_all(x);
  scale_(s, 1.0 / static_cast<double>(std::max<std::int64_t>(x.numel(), 1)));
  return s;
}

Tensor argmax_mask(const Tensor& x, int axis_in) {
  int axis = x.shape().axis(axis_in, "argmax_mask");
  std::int64_t outer = x.shape().span_numel(0, axis), n = x.shape()[axis], inner = x.shape().span_numel(axis + 1, x.rank());
  Tensor mask = Tensor::zeros(x.shape(), x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* p = x.data<T>();
    T* m = mask.data<T>();
    for (std::int64_t o = 0; o < outer; ++o)
      for (std::int64_t c = 0; c < inner; ++c) {
        const T* base = p + o * n * inner + c;
        std::int64_t best = 0;
        for (std::int64_t r = 1; r < n; ++r)
          if (base[r * inner] > base[best * inner]) best = r;
        if (n) m[o * n * inner + best * inner + c] = T(1);
      }
  });
  return mask;
}

namespace {

// The first maximum of each column of one [n, inner] slab: which[c] = argmax_r x[r, c],
// written with selects so that the loop vectorises.
template <class T> void first_maxima(const T* x, std::int64_t n, std::int64_t inner, T* best, std::int64_t* which) {
  std::copy_n(x, inner, best);
  std::fill_n(which, inner, std::int64_t{0});
  for (std::int64_t r = 1; r < n; ++r)
    for (std::int64_t c = 0; c < inner; ++c) {
      const T v = x[r * inner + c];
      const bool higher = v > best[c];
      best[c] = higher ? v : best[c];
      which[c] = higher ? r : which[c];
    }
}

}  // namespace

Tensor max_backward(const Tensor& x, const Tensor& g, int axis_in) {
  int axis = x.shape().axis(axis_in, "max_backward");
  check_same_dtype(x, g, "max_backward");
  const std::int64_t outer = x.shape().span_numel(0, axis), n = x.shape()[axis], inner = x.shape().span_numel(axis + 1, x.rank());
  if (n == 0 || g.numel() != outer * inner)
    fail("[max_backward] gradient {} does not match input {} reduced over axis {}", g.shape().str(), x.shape().str(), axis);
  Tensor gx = Tensor::empty(x.shape(), x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T *px = x.data<T>(), *pg = g.data<T>();
    T* out = gx.data<T>();
    parallel_for(outer, std::max<std::int64_t>(1, kParallelGrain / std::max<std::int64_t>(n * inner, 1)), [&](std::int64_t b, std::int64_t e) {
      std::vector<T> best(static_cast<std::size_t>(inner));
      std::vector<std::int64_t> which(static_cast<std::size_t>(inner));
      for (std::int64_t o = b; o < e; ++o) {
        first_maxima(px + o * n * inner, n, inner, best.data(), which.data());
        const T* go = pg + o * inner;
        T* slab = out + o * n * inner;
        for (std::int64_t r = 0; r < n; ++r)
          for (std::int64_t c = 0; c < inner; ++c) slab[r * inner + c] = which[c] == r ? go[c] : T(0);
      }
    });
  });
  return gx;
}

Tensor sum_to(const Tensor& x, const Shape& shape) {
  if (x.shape() == shape) return x;
  if (!(broadcast_shapes(shape, x.shape(), "sum_to") == x.shape()))
    fail("[sum_to] cannot sum {} down to {}", x.shape().str(), shape.str());
  int lead = x.rank() - shape.rank();
  std::vector<int> axes;
  for (int i = 0; i < x.rank(); ++i)
    if (i < lead || (shape[i - lead] == 1 && x.shape()[i] != 1)) axes.push_back(i);
  return sum(x, axes, false).reshape(shape);
}

}  // namespace mograd
