#include "tensor/tensor.h"

#include <cstring>
#include <fmt/format.h>

#include "tensor/allocation_limit.h"
#include "tensor/storage_pool.h"

namespace mograd {

struct Tensor::Storage {
  void* ptr;
  std::size_t bytes;
  explicit Storage(std::size_t n) : ptr(storage_pool::allocate(n)), bytes(n) {}
  ~Storage() { storage_pool::release(ptr, bytes); }
  Storage(const Storage&) = delete;
  Storage& operator=(const Storage&) = delete;
};

Tensor Tensor::empty(const Shape& shape, Dtype dtype) {
  Tensor t;
  t.shape_ = shape;
  t.dtype_ = dtype;
  AllocationLimit::charge(t.nbytes());
  t.storage_ = std::make_shared<Storage>(t.nbytes());
  return t;
}

Tensor Tensor::zeros(const Shape& shape, Dtype dtype) {
  Tensor t = empty(shape, dtype);
  std::memset(t.raw(), 0, t.nbytes());
  return t;
}

Tensor Tensor::full(const Shape& shape, double value, Dtype dtype) {
  Tensor t = empty(shape, dtype);
  dispatch(dtype, [&](auto tag) {
    using T = decltype(tag);
    std::fill_n(t.data<T>(), t.numel(), static_cast<T>(value));
  });
  return t;
}

Tensor Tensor::ones(const Shape& shape, Dtype dtype) { return full(shape, 1.0, dtype); }
Tensor Tensor::scalar(double value, Dtype dtype) { return full(Shape{}, value, dtype); }

Tensor Tensor::from(std::span<const double> values, const Shape& shape, Dtype dtype) {
  if (static_cast<std::int64_t>(values.size()) != shape.numel())
    fail("[tensor] {} values given for shape {} ({} elements)", values.size(), shape.str(), shape.numel());
  Tensor t = empty(shape, dtype);
  dispatch(dtype, [&](auto tag) {
    using T = decltype(tag);
    T* d = t.data<T>();
    for (std::size_t i = 0; i < values.size(); ++i) d[i] = static_cast<T>(values[i]);
  });
  return t;
}

Tensor Tensor::from(std::initializer_list<double> values, const Shape& shape, Dtype dtype) {
  return from(std::span(values.begin(), values.size()), shape, dtype);
}

Tensor Tensor::arange(std::int64_t n, Dtype dtype) {
  Tensor t = empty(Shape{n}, dtype);
  dispatch(dtype, [&](auto tag) {
    using T = decltype(tag);
    T* d = t.data<T>();
    for (std::int64_t i = 0; i < n; ++i) d[i] = static_cast<T>(i);
  });
  return t;
}

void* Tensor::raw() const {
  if (!storage_) throw Error("[tensor] access to an undefined tensor");
  return static_cast<char*>(storage_->ptr) + offset_ * static_cast<std::int64_t>(dtype_size(dtype_));
}

Tensor Tensor::reshape(std::span<const std::int64_t> dims) const {
  std::vector<std::int64_t> d(dims.begin(), dims.end());
  int infer = -1;
  std::int64_t known = 1;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i] == -1) {
      if (infer >= 0) fail("[reshape] more than one -1 in the new shape of a {} tensor", shape_.str());
      infer = static_cast<int>(i);
    } else {
      known *= d[i];
    }
  }
  if (infer >= 0) {
    if (known == 0 || numel() % known != 0)
      fail("[reshape] cannot infer the -1 dimension reshaping {} ({} elements)", shape_.str(), numel());
    d[infer] = numel() / known;
  }
  return reshape(Shape(std::span<const std::int64_t>(d)));
}

Tensor Tensor::reshape(std::initializer_list<std::int64_t> dims) const {
  return reshape(std::span<const std::int64_t>(dims.begin(), dims.size()));
}

Tensor Tensor::reshape(const Shape& shape) const {
  if (shape.numel() != numel())
    fail("[reshape] cannot reshape {} ({} elements) to {} ({} elements)", shape_.str(), numel(), shape.str(), shape.numel());
  Tensor t = *this;
  t.shape_ = shape;
  return t;
}

Tensor Tensor::narrow_rows(std::int64_t begin, std::int64_t end) const {
  if (rank() == 0 || begin < 0 || end < begin || end > shape_[0])
    fail("[narrow_rows] rows [{}, {}) out of range for shape {}", begin, end, shape_.str());
  Tensor t = *this;
  t.offset_ += begin * shape_.span_numel(1, rank());
  t.shape_[0] = end - begin;
  return t;
}

Tensor Tensor::clone() const {
  Tensor t = empty(shape_, dtype_);
  std::memcpy(t.raw(), raw(), nbytes());
  return t;
}

Tensor Tensor::to(Dtype dtype) const {
  if (dtype == dtype_) return clone();
  Tensor t = empty(shape_, dtype);
  dispatch(dtype_, [&](auto src_tag) {
    using S = decltype(src_tag);
    dispatch(dtype, [&](auto dst_tag) {
      using D = decltype(dst_tag);
      const S* s = data<S>();
      D* d = t.data<D>();
      for (std::int64_t i = 0; i < numel(); ++i) d[i] = static_cast<D>(s[i]);
    });
  });
  return t;
}

void Tensor::copy_from(const Tensor& src) {
  check_same_shape(*this, src, "copy_from");
  check_same_dtype(*this, src, "copy_from");
  std::memmove(raw(), src.raw(), nbytes());
}

double Tensor::item() const {
  if (numel() != 1) fail("[item] tensor of shape {} has {} elements, expected 1", shape_.str(), numel());
  return dispatch(dtype_, [&](auto tag) { return static_cast<double>(*data<decltype(tag)>()); });
}

double Tensor::at(std::initializer_list<std::int64_t> index) const {
  if (static_cast<int>(index.size()) != rank())
    fail("[at] {} indices for a tensor of rank {}", index.size(), rank());
  auto strides = shape_.strides();
  std::int64_t flat = 0;
  int i = 0;
  for (std::int64_t ix : index) {
    if (ix < 0 || ix >= shape_[i]) fail("[at] index {} out of range for axis {} of shape {}", ix, i, shape_.str());
    flat += ix * strides[i++];
  }
  return dispatch(dtype_, [&](auto tag) { return static_cast<double>(data<decltype(tag)>()[flat]); });
}

std::vector<double> Tensor::to_vector() const {
  std::vector<double> v(static_cast<std::size_t>(numel()));
  dispatch(dtype_, [&](auto tag) {
    const auto* d = data<decltype(tag)>();
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<double>(d[i]);
  });
  return v;
}

std::string Tensor::str() const {
  if (!defined()) return "Tensor(undefined)";
  std::vector<double> v = to_vector();
  if (v.size() > 16) v.resize(16);
  return fmt::format("Tensor{} {} {{{}{}}}", shape_.str(), dtype_name(dtype_), fmt::join(v, ", "),
                     numel() > 16 ? ", ..." : "");
}

void check_same_shape(const Tensor& a, const Tensor& b, const char* op) {
  if (!(a.shape() == b.shape())) fail("[{}] expected shapes to match: {} and {}", op, a.shape().str(), b.shape().str());
}

void check_same_dtype(const Tensor& a, const Tensor& b, const char* op) {
  if (a.dtype() != b.dtype())
    fail("[{}] expected dtypes to match: {} and {}", op, dtype_name(a.dtype()), dtype_name(b.dtype()));
}

}  // namespace mograd
