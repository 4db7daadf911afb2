#pragma once
// Eigen views onto tensor buffers: kernels map memory, they never copy it.
#include <Eigen/Core>

#include "tensor/tensor.h"

namespace mograd {

template <class T> using ArrayMap = Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>, Eigen::Aligned64>;
template <class T> using ConstArrayMap = Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>>;
template <class T> using Segment = Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>>;
template <class T> using ConstSegment = Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>>;

template <class T> using RowMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class T> using MatrixMap = Eigen::Map<RowMatrix<T>>;
template <class T> using ConstMatrixMap = Eigen::Map<const RowMatrix<T>>;
// A row-major matrix whose rows are `stride` elements apart (rows may overlap).
template <class T> using ConstStridedMatrixMap = Eigen::Map<const RowMatrix<T>, 0, Eigen::OuterStride<>>;

template <class T> ConstMatrixMap<T> as_matrix(const Tensor& t, std::int64_t rows, std::int64_t cols) {
  return ConstMatrixMap<T>(t.data<T>(), rows, cols);
}
template <class T> MatrixMap<T> as_matrix(Tensor& t, std::int64_t rows, std::int64_t cols) {
  return MatrixMap<T>(t.data<T>(), rows, cols);
}

}  // namespace mograd
