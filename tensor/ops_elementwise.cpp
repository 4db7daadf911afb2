#include "tensor/ops_elementwise.h"

#include <cmath>
#include <tuple>

#include "tensor/eigen_map.h"
#include "tensor/parallel.h"
#include "tensor/simd.h"

namespace mograd {
namespace {

// out[i] = f(x[i]) where f maps an Eigen array segment to an array expression.
template <class F> Tensor map_unary(const Tensor& x, F f) {
  Tensor out = Tensor::empty(x.shape(), x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* in = x.data<T>();
    T* o = out.data<T>();
    parallel_for_elements(x.numel(), [&](std::int64_t b, std::int64_t e) {
      Segment<T>(o + b, e - b) = f(ConstSegment<T>(in + b, e - b));
    });
  });
  return out;
}

// The broadcast of two operands over their output shape, with adjacent dimensions merged
// wherever both operands step through them the same way, so that the innermost loop is as
// long as possible (a bias add over [B, T, C] becomes [B*T, C] with a stride-0 row).
struct BroadcastPlan {
  int rank = 0;
  std::int64_t dims[kMaxRank];
  std::int64_t stride_a[kMaxRank], stride_b[kMaxRank];

  BroadcastPlan(const Shape& out, const Shape& a, const Shape& b) {
    std::int64_t sa[kMaxRank], sb[kMaxRank];
    fill_strides(out, a, sa);
    fill_strides(out, b, sb);
    for (int i = 0; i < out.rank(); ++i) {
      if (out[i] == 1) continue;  // size-1 dims contribute nothing
      if (rank > 0 && stride_a[rank - 1] == sa[i] * out[i] && stride_b[rank - 1] == sb[i] * out[i]) {
        dims[rank - 1] *= out[i];  // merge into the previous dimension
        stride_a[rank - 1] = sa[i];
        stride_b[rank - 1] = sb[i];
        continue;
      }
      dims[rank] = out[i];
      stride_a[rank] = sa[i];
      stride_b[rank] = sb[i];
      ++rank;
    }
    if (rank == 0) {  // a scalar result
      dims[0] = 1;
      stride_a[0] = stride_b[0] = 0;
      rank = 1;
    }
  }

  static void fill_strides(const Shape& out, const Shape& in, std::int64_t* s) {
    auto contiguous = in.strides();
    int shift = out.rank() - in.rank();
    for (int i = 0; i < out.rank(); ++i) {
      int j = i - shift;
      s[i] = (j < 0 || in[j] == 1) ? 0 : contiguous[j];
    }
  }
};

// out = f(a, b) over `shape`, which both operands broadcast to; f maps two Eigen array
// expressions to one.
template <class F> Tensor map_binary_to(const Shape& shape, const Tensor& a, const Tensor& b, const char* op, F f) {
  check_same_dtype(a, b, op);
  Tensor out = Tensor::empty(shape, a.dtype());
  dispatch(a.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* pa = a.data<T>();
    const T* pb = b.data<T>();
    T* po = out.data<T>();
    if (out.numel() == 0) return;
    if (a.shape() == shape && b.shape() == shape) {
      parallel_for_elements(out.numel(), [&](std::int64_t s, std::int64_t e) {
        Segment<T>(po + s, e - s) = f(ConstSegment<T>(pa + s, e - s), ConstSegment<T>(pb + s, e - s));
      });
      return;
    }
    BroadcastPlan plan(shape, a.shape(), b.shape());
    const int last = plan.rank - 1;
    const std::int64_t inner = plan.dims[last];
    const std::int64_t rows = out.numel() / inner;
    const std::int64_t ia = plan.stride_a[last], ib = plan.stride_b[last];
    auto run_row = [&](std::int64_t row) {
      // Offsets of this row in a and b, from its multi-index over the outer dimensions.
      std::int64_t oa = 0, ob = 0, rest = row;
      for (int d = last - 1; d >= 0; --d) {
        std::int64_t i = rest % plan.dims[d];
        rest /= plan.dims[d];
        oa += i * plan.stride_a[d];
        ob += i * plan.stride_b[d];
      }
      Segment<T> o(po + row * inner, inner);
      using Arr = Eigen::Array<T, Eigen::Dynamic, 1>;
      if (ia && ib) o = f(ConstSegment<T>(pa + oa, inner), ConstSegment<T>(pb + ob, inner));
      else if (ia) o = f(ConstSegment<T>(pa + oa, inner), Arr::Constant(inner, pb[ob]));
      else if (ib) o = f(Arr::Constant(inner, pa[oa]), ConstSegment<T>(pb + ob, inner));
      else o = f(Arr::Constant(inner, pa[oa]), Arr::Constant(inner, pb[ob]));
    };
    std::int64_t grain = std::max<std::int64_t>(1, kParallelGrain / std::max<std::int64_t>(inner, 1));
    parallel_for(rows, grain, [&](std::int64_t s, std::int64_t e) {
      for (std::int64_t r = s; r < e; ++r) run_row(r);
    });
  });
  return out;
}

template <class F> Tensor map_binary(const Tensor& a, const Tensor& b, const char* op, F f) {
  Shape shape = a.shape() == b.shape() ? a.shape() : broadcast_shapes(a.shape(), b.shape(), op);
  return map_binary_to(shape, a, b, op, f);
}

template <class T> using Arr = Eigen::Array<T, Eigen::Dynamic, 1>;

// out[i] = f(x[i], more[i]...) over operands of x's shape, as a plain loop on local
// pointers. For selects and comparisons: Eigen 3.4 runs select() and the cast of a
// comparison one value at a time, where GCC vectorises this loop (every operand is read
// unconditionally, so a select becomes a blend).
template <class F, class... More> Tensor map_pointwise(F f, const Tensor& x, const More&... more) {
  Tensor out = Tensor::empty(x.shape(), x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    T* o = out.data<T>();
    const std::tuple<const T*, decltype(more.template data<T>())...> in{x.data<T>(), more.template data<T>()...};
    parallel_for_elements(x.numel(), [&](std::int64_t b, std::int64_t e) {
      std::apply(
          [&](auto... p) {
            T* __restrict out_p = o;
            for (std::int64_t i = b; i < e; ++i) out_p[i] = f(p[i]...);
          },
          in);
    });
  });
  return out;
}

}  // namespace

Tensor neg(const Tensor& x) { return map_unary(x, [](const auto& v) { return -v; }); }
Tensor exp(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.exp(); }); }
Tensor log(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.log(); }); }
Tensor sqrt(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.sqrt(); }); }
Tensor abs(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.abs(); }); }
Tensor sign(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.sign(); }); }
Tensor sigmoid(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.logistic(); }); }
Tensor tanh(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.tanh(); }); }
Tensor square(const Tensor& x) { return map_unary(x, [](const auto& v) { return v.square(); }); }
Tensor relu(const Tensor& x) {
  return map_unary(x, [](const auto& v) { return v.max(typename std::decay_t<decltype(v)>::Scalar(0)); });
}

// Written with max/min rather than select(): Eigen 3.4 does not vectorise select, and these
// run over every activation of the U-Net.
Tensor leaky_relu(const Tensor& x, double slope) {
  return map_unary(x, [slope](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::Scalar;
    return v.max(T(0)) + T(slope) * v.min(T(0));
  });
}

template <class T> void elu_values(const T* in, T* out, std::int64_t n, double alpha) {
  ConstSegment<T> v(in, n);
  Segment<T>(out, n) = v.max(T(0)) + T(alpha) * (v.min(T(0)).exp() - T(1));
}
template void elu_values<float>(const float*, float*, std::int64_t, double);
template void elu_values<double>(const double*, double*, std::int64_t, double);

Tensor elu(const Tensor& x, double alpha) {
  Tensor out = Tensor::empty(x.shape(), x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    const T* in = x.data<T>();
    T* o = out.data<T>();
    parallel_for_elements(x.numel(), [&](std::int64_t b, std::int64_t e) { elu_values(in + b, o + b, e - b, alpha); });
  });
  return out;
}

Tensor pow(const Tensor& x, double p) {
  if (p == 2.0) return square(x);
  return map_unary(x, [p](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::Scalar;
    return v.pow(T(p));
  });
}

Tensor clamp(const Tensor& x, double lo, double hi) {
  if (lo > hi) fail("[clamp] lower bound {} is above upper bound {}", lo, hi);
  return map_unary(x, [lo, hi](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::Scalar;
    return v.max(T(lo)).min(T(hi));
  });
}

Tensor add_scalar(const Tensor& x, double s) {
  return map_unary(x, [s](const auto& v) { return v + typename std::decay_t<decltype(v)>::Scalar(s); });
}
Tensor mul_scalar(const Tensor& x, double s) {
  return map_unary(x, [s](const auto& v) { return v * typename std::decay_t<decltype(v)>::Scalar(s); });
}

Tensor gt_scalar(const Tensor& x, double s) {
  return map_pointwise([s](auto v) { return v > decltype(v)(s) ? decltype(v)(1) : decltype(v)(0); }, x);
}

Tensor in_range(const Tensor& x, double lo, double hi) {
  return map_unary(x, [lo, hi](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::Scalar;
    return ((v >= T(lo)) && (v <= T(hi))).template cast<T>();
  });
}

Tensor positive_or(const Tensor& x, double otherwise) {
  return map_unary(x, [otherwise](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::Scalar;
    auto positive = (v > T(0)).template cast<T>();  // exactly 1 or `otherwise`, no select
    return positive + T(otherwise) * (T(1) - positive);
  });
}

Tensor add(const Tensor& a, const Tensor& b) { return map_binary(a, b, "add", [](const auto& x, const auto& y) { return x + y; }); }
Tensor sub(const Tensor& a, const Tensor& b) { return map_binary(a, b, "sub", [](const auto& x, const auto& y) { return x - y; }); }
Tensor mul(const Tensor& a, const Tensor& b) { return map_binary(a, b, "mul", [](const auto& x, const auto& y) { return x * y; }); }
Tensor div(const Tensor& a, const Tensor& b) { return map_binary(a, b, "div", [](const auto& x, const auto& y) { return x / y; }); }
Tensor pow(const Tensor& a, const Tensor& b) {
  return map_binary(a, b, "pow", [](const auto& x, const auto& y) { return x.pow(y); });
}
Tensor maximum(const Tensor& a, const Tensor& b) {
  return map_binary(a, b, "maximum", [](const auto& x, const auto& y) { return x.max(y); });
}
Tensor minimum(const Tensor& a, const Tensor& b) {
  return map_binary(a, b, "minimum", [](const auto& x, const auto& y) { return x.min(y); });
}
Tensor greater(const Tensor& a, const Tensor& b) {
  return map_binary(a, b, "greater", [](const auto& x, const auto& y) {
    using T = typename std::decay_t<decltype(x)>::Scalar;
    return (x > y).template cast<T>();
  });
}
Tensor equal(const Tensor& a, const Tensor& b) {
  return map_binary(a, b, "equal", [](const auto& x, const auto& y) {
    using T = typename std::decay_t<decltype(x)>::Scalar;
    return (x == y).template cast<T>();
  });
}

Tensor where(const Tensor& cond, const Tensor& a, const Tensor& b) {
  check_same_shape(cond, a, "where");
  check_same_shape(a, b, "where");
  check_same_dtype(cond, a, "where");
  check_same_dtype(a, b, "where");
  return map_pointwise([](auto c, auto va, auto vb) { return c != decltype(c)(0) ? va : vb; }, cond, a, b);
}

Tensor elu_backward(const Tensor& x, const Tensor& y, const Tensor& g, double alpha) {
  check_same_shape(x, y, "elu_backward");
  check_same_shape(x, g, "elu_backward");
  check_same_dtype(x, y, "elu_backward");
  check_same_dtype(x, g, "elu_backward");
  Tensor out = Tensor::empty(x.shape(), x.dtype());
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    namespace ei = Eigen::internal;
    using Pk = simd::Packet<T>;
    constexpr std::int64_t L = simd::kLanes<T>;
    const T *px = x.data<T>(), *py = y.data<T>(), *pg = g.data<T>();
    T* po = out.data<T>();
    const T a = static_cast<T>(alpha);
    // g where x > 0, else g·(y + α), as a packet select: written as `?:` on scalars (or as an
    // Eigen select, which 3.4 does not vectorise) it kept a branch per element, a fifth of a
    // regressor step (`mograd bench regressor`: its U-Nets are ELUs). The same operations as
    // the scalar tail, so the same bits.
    parallel_for_elements(x.numel(), [&](std::int64_t b, std::int64_t e) {
      std::int64_t i = b;
      for (; i + L <= e; i += L) {
        const Pk vg = ei::ploadu<Pk>(pg + i);
        const Pk negative = ei::pmul(vg, ei::padd(ei::ploadu<Pk>(py + i), ei::pset1<Pk>(a)));
        const Pk positive = ei::pcmp_lt(ei::pzero(vg), ei::ploadu<Pk>(px + i));
        ei::pstoreu(po + i, ei::pselect(positive, vg, negative));
      }
      for (; i < e; ++i) po[i] = px[i] > T(0) ? pg[i] : pg[i] * (py[i] + a);
    });
  });
  return out;
}

Tensor broadcast_to(const Tensor& x, const Shape& shape) {
  if (x.shape() == shape) return x.clone();
  if (!(broadcast_shapes(x.shape(), shape, "broadcast_to") == shape))
    fail("[broadcast_to] cannot broadcast {} to {}", x.shape().str(), shape.str());
  return map_binary_to(shape, x, x, "broadcast_to", [](const auto& v, const auto&) { return v; });
}

void fill_(Tensor& x, double value) {
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    std::fill_n(x.data<T>(), x.numel(), static_cast<T>(value));
  });
}

void scale_(Tensor& x, double s) {
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    T* p = x.data<T>();
    parallel_for_elements(x.numel(), [&](std::int64_t b, std::int64_t e) { Segment<T>(p + b, e - b) *= T(s); });
  });
}

void add_(Tensor& x, const Tensor& y) {
  if (x.shape() == y.shape()) return axpy_(x, 1.0, y);
  // y must broadcast to x's own shape (leading 1s aside), never x to a larger one.
  if (broadcast_shapes(x.shape(), y.shape(), "add_").numel() != x.numel())
    fail("[add_] cannot add {} into {} in place", y.shape().str(), x.shape().str());
  x.copy_from(add(x, y).reshape(x.shape()));
}

void axpy_(Tensor& x, double alpha, const Tensor& y) {
  check_same_shape(x, y, "axpy_");
  check_same_dtype(x, y, "axpy_");
  dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    T* p = x.data<T>();
    const T* q = y.data<T>();
    parallel_for_elements(x.numel(), [&](std::int64_t b, std::int64_t e) {
      Segment<T>(p + b, e - b) += T(alpha) * ConstSegment<T>(q + b, e - b);
    });
  });
}

bool all_finite(const Tensor& x) {
  return dispatch(x.dtype(), [&](auto tag) {
    using T = decltype(tag);
    return ConstSegment<T>(x.data<T>(), x.numel()).isFinite().all();
  });
}

std::pair<std::int64_t, double> first_non_finite(const Tensor& x) {
  return dispatch(x.dtype(), [&](auto tag) -> std::pair<std::int64_t, double> {
    using T = decltype(tag);
    const T* p = x.data<T>();
    for (std::int64_t i = 0, n = x.numel(); i < n; ++i)
      if (!std::isfinite(p[i])) return {i, static_cast<double>(p[i])};
    return {-1, 0.0};
  });
}

double max_abs_diff(const Tensor& a, const Tensor& b) {
  check_same_shape(a, b, "max_abs_diff");
  check_same_dtype(a, b, "max_abs_diff");
  if (a.numel() == 0) return 0.0;
  return dispatch(a.dtype(), [&](auto tag) {
    using T = decltype(tag);
    return static_cast<double>((ConstSegment<T>(a.data<T>(), a.numel()) - ConstSegment<T>(b.data<T>(), b.numel())).abs().maxCoeff());
  });
}

}  // namespace mograd
