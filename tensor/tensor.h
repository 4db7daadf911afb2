#pragma once
// Tensor: a shape over one contiguous, row-major, 64-byte-aligned buffer.
//
// Copies are shallow (they share the buffer); clone() copies the data. A tensor may be a
// view at an element offset into a larger buffer (reshape, slice along the first axis),
// so `data()` is always the first element of *this* tensor. Kernels live in free
// functions (tensor/ops_*.h); this class only owns memory and describes it.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tensor/dtype.h"
#include "tensor/error.h"
#include "tensor/shape.h"

namespace mograd {

class Tensor {
 public:
  Tensor() = default;  // undefined: no storage, defined() is false

  // Uninitialised memory from the storage pool.
  static Tensor empty(const Shape& shape, Dtype dtype = Dtype::f32);
  static Tensor zeros(const Shape& shape, Dtype dtype = Dtype::f32);
  static Tensor ones(const Shape& shape, Dtype dtype = Dtype::f32);
  static Tensor full(const Shape& shape, double value, Dtype dtype = Dtype::f32);
  static Tensor scalar(double value, Dtype dtype = Dtype::f32);  // rank 0
  // Copies `values` (row-major) into a new tensor of `shape`.
  static Tensor from(std::span<const double> values, const Shape& shape, Dtype dtype = Dtype::f32);
  static Tensor from(std::initializer_list<double> values, const Shape& shape, Dtype dtype = Dtype::f32);
  // 0, 1, ..., n-1
  static Tensor arange(std::int64_t n, Dtype dtype = Dtype::f32);

  bool defined() const { return storage_ != nullptr; }
  const Shape& shape() const { return shape_; }
  int rank() const { return shape_.rank(); }
  std::int64_t numel() const { return shape_.numel(); }
  std::int64_t size(int axis) const { return shape_[shape_.axis(axis, "size")]; }
  Dtype dtype() const { return dtype_; }
  std::size_t nbytes() const { return static_cast<std::size_t>(numel()) * dtype_size(dtype_); }

  // Typed access; throws when T is not the tensor's dtype.
  template <class T> T* data() {
    check_dtype<T>();
    return static_cast<T*>(raw());
  }
  template <class T> const T* data() const {
    check_dtype<T>();
    return static_cast<const T*>(raw());
  }
  void* raw() const;

  // Shares the buffer: a view with another shape of the same numel (one dim may be -1).
  Tensor reshape(std::span<const std::int64_t> dims) const;
  Tensor reshape(std::initializer_list<std::int64_t> dims) const;
  Tensor reshape(const Shape& shape) const;
  // Shares the buffer: rows [begin, end) of the first axis.
  Tensor narrow_rows(std::int64_t begin, std::int64_t end) const;

  Tensor clone() const;
  Tensor to(Dtype dtype) const;  // converts (a clone when dtype already matches)
  void copy_from(const Tensor& src);  // same shape and dtype; overwrites this buffer

  double item() const;                                // the only element, as double
  double at(std::initializer_list<std::int64_t> index) const;  // one element, as double
  std::vector<double> to_vector() const;              // all elements, as double
  bool shares_storage(const Tensor& other) const { return storage_ == other.storage_; }
  // No other tensor (copy or view) refers to this one's buffer: writing it in place
  // changes nothing anyone else can read.
  bool sole_owner() const { return storage_ && storage_.use_count() == 1; }
  std::string str() const;  // "Tensor[2, 3] float32 {...}"

 private:
  struct Storage;
  template <class T> void check_dtype() const {
    if (dtype_of<T>() != dtype_) fail("[tensor] a {} tensor accessed as {}", dtype_name(dtype_), dtype_name(dtype_of<T>()));
  }

  std::shared_ptr<Storage> storage_;
  std::int64_t offset_ = 0;  // in elements
  Shape shape_;
  Dtype dtype_ = Dtype::f32;
};

// "[op] expected shapes to match: [..] and [..]"
void check_same_shape(const Tensor& a, const Tensor& b, const char* op);
void check_same_dtype(const Tensor& a, const Tensor& b, const char* op);

}  // namespace mograd
