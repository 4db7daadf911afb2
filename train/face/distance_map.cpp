#include "train/face/distance_map.h"

#include <algorithm>
#include <cmath>

#include "autograd/ops.h"
#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "tensor/ops_linalg.h"
#include "tensor/ops_shape.h"

namespace mograd {

double smoothed_length(double squared_length) {
  return std::sqrt(squared_length + kEuclideanSmoothing * kEuclideanSmoothing) - kEuclideanSmoothing;
}

int axis_component(char axis) {
  switch (axis) {
    case 'x': return 0;
    case 'y': return 1;
    case 'z': return 2;
    default: fail("[rig] distance axis must be 'x', 'y', 'z' or 'e', got '{}'", axis);
  }
}

KeptCorrectives keep_correctives(const std::vector<RigCorrective>& correctives, const std::vector<std::int64_t>& new_index) {
  KeptCorrectives kept;
  for (std::size_t k = 0; k < correctives.size(); ++k) {
    const std::int64_t a = new_index.at(correctives[k].channel_a), b = new_index.at(correctives[k].channel_b);
    if (a < 0 || b < 0) continue;
    kept.correctives.push_back({a, b});
    kept.rows.push_back(static_cast<std::int64_t>(k));
  }
  return kept;
}

namespace {

Tensor in_dtype(const Tensor& t, Dtype dt) { return t.dtype() == dt ? t : t.to(dt); }

// The columns of `which` taken from rows of `table` [R, V, 3]: (t_b − t_a) in each
// component a distance reads → [R, M] doubles.
std::vector<double> difference_columns(const Tensor& table, const std::vector<RigDistance>& distances,
                                       const std::vector<std::int64_t>& which) {
  const std::int64_t R = table.size(0), V = table.size(1);
  const std::vector<double> t = table.to_vector();
  std::vector<double> out;
  for (std::int64_t r = 0; r < R; ++r)
    for (std::int64_t k : which) {
      const RigDistance& d = distances[k];
      auto diff = [&](int ax) { return t[(r * V + d.vertex_b) * 3 + ax] - t[(r * V + d.vertex_a) * 3 + ax]; };
      if (d.axis == 'e') out.insert(out.end(), {diff(0), diff(1), diff(2)});
      else out.push_back(diff(axis_component(d.axis)));
    }
  return out;
}

}  // namespace

DistanceMap::DistanceMap(const Tensor& neutral, const Tensor& deltas, const std::vector<RigCorrective>& correctives,
                         const Tensor& corrective_deltas, const std::vector<RigDistance>& distances,
                         const std::vector<std::int64_t>& which)
    : correctives_(correctives), num_distances_(static_cast<std::int64_t>(which.size())) {
  const std::int64_t C = deltas.size(0), V = deltas.size(1), K = static_cast<std::int64_t>(correctives.size());
  for (std::size_t i = 0; i < which.size(); ++i) {
    const std::int64_t k = which[i];
    if (k < 0 || k >= static_cast<std::int64_t>(distances.size()))
      fail("[distance map] distance {} out of range [0, {})", k, distances.size());
    const RigDistance& d = distances[k];
    if (d.vertex_a < 0 || d.vertex_a >= V || d.vertex_b < 0 || d.vertex_b >= V)
      fail("[distance map] distance '{}' uses vertices {} and {}, the rig has {}", d.name, d.vertex_a, d.vertex_b, V);
    if (d.axis == 'e') euclidean_.push_back(static_cast<std::int64_t>(i));
    else axis_component(d.axis);
  }
  const std::int64_t M = num_distances_ + 2 * static_cast<std::int64_t>(euclidean_.size());
  offset_ = Tensor::from(difference_columns(neutral.reshape({1, V, 3}), distances, which), {M});
  basis_ = Tensor::from(difference_columns(deltas, distances, which), {C, M});
  if (K > 0) corrective_basis_ = Tensor::from(difference_columns(corrective_deltas, distances, which), {K, M});
  index_columns();
}

DistanceMap::DistanceMap(Tensor offset, Tensor basis, Tensor corrective_basis, std::vector<RigCorrective> correctives,
                         std::vector<std::int64_t> euclidean, std::int64_t num_distances)
    : offset_(std::move(offset)),
      basis_(std::move(basis)),
      corrective_basis_(std::move(corrective_basis)),
      correctives_(std::move(correctives)),
      euclidean_(std::move(euclidean)),
      num_distances_(num_distances) {
  const std::int64_t M = num_distances_ + 2 * static_cast<std::int64_t>(euclidean_.size());
  const std::int64_t K = static_cast<std::int64_t>(correctives_.size());
  if (!offset_.defined() || !(offset_.shape() == Shape{M}))
    fail("[distance map] offset must be [{}] ({} distances, {} Euclidean), got {}", M, num_distances_, euclidean_.size(),
         offset_.defined() ? offset_.shape().str() : "undefined");
  if (!basis_.defined() || basis_.rank() != 2 || basis_.size(1) != M)
    fail("[distance map] basis must be [C, {}], got {}", M, basis_.defined() ? basis_.shape().str() : "undefined");
  if (K > 0 && (!corrective_basis_.defined() || !(corrective_basis_.shape() == Shape{K, M})))
    fail("[distance map] corrective basis must be [{}, {}] ({} correctives), got {}", K, M, K,
         corrective_basis_.defined() ? corrective_basis_.shape().str() : "undefined");
  for (std::size_t i = 0; i < euclidean_.size(); ++i)
    if (euclidean_[i] < 0 || euclidean_[i] >= num_distances_ || (i > 0 && euclidean_[i] <= euclidean_[i - 1]))
      fail("[distance map] Euclidean distances must be ascending indices in [0, {}), got {} at {}", num_distances_,
           euclidean_[i], i);
  for (const RigCorrective& c : correctives_)
    if (c.channel_a < 0 || c.channel_a >= num_channels() || c.channel_b < 0 || c.channel_b >= num_channels())
      fail("[distance map] corrective of channels {} and {}, the map has {}", c.channel_a, c.channel_b, num_channels());
  index_columns();
}

DistanceMap DistanceMap::linear(Tensor d0, Tensor a) {
  if (!d0.defined() || d0.rank() != 1) fail("[distance map] d0 must be [D], got {}", d0.defined() ? d0.shape().str() : "undefined");
  const std::int64_t D = d0.size(0);
  return DistanceMap(std::move(d0), std::move(a), Tensor(), {}, {}, D);
}

void DistanceMap::index_columns() {
  first_column_.clear();
  axis_columns_.clear();
  euclidean_columns_.clear();
  order_.assign(num_distances_, 0);
  const auto De = static_cast<std::int64_t>(euclidean_.size());
  std::int64_t column = 0, next_euclidean = 0;
  for (std::int64_t k = 0; k < num_distances_; ++k) {
    first_column_.push_back(column);
    if (next_euclidean < De && euclidean_[next_euclidean] == k) {
      order_[k] = (num_distances_ - De) + next_euclidean++;
      for (int ax = 0; ax < 3; ++ax) euclidean_columns_.push_back(column++);
    } else {
      order_[k] = static_cast<std::int64_t>(axis_columns_.size());
      axis_columns_.push_back(column++);
    }
  }
  pair_a_.clear();
  pair_b_.clear();
  for (const RigCorrective& c : correctives_) {
    pair_a_.push_back(c.channel_a);
    pair_b_.push_back(c.channel_b);
  }
  at_neutral_ = (*this)(Tensor::zeros({num_channels()}, Dtype::f64)).to(Dtype::f32);
}

Var DistanceMap::columns(const Var& w) const {
  const Dtype dt = w.dtype();
  const Var u = add(matmul(w, Var(in_dtype(basis_, dt))), Var(in_dtype(offset_, dt)));
  if (correctives_.empty()) return u;
  const Var pairs = mul(index_select(w, 1, pair_a_), index_select(w, 1, pair_b_));
  return add(u, matmul(pairs, Var(in_dtype(corrective_basis_, dt))));
}

Var DistanceMap::operator()(const Var& weights) const {
  const std::int64_t C = num_channels();
  if (weights.rank() < 1 || weights.size(-1) != C)
    fail("[distance map] expects weights [..., C] with C = {}, got {}", C, weights.shape().str());
  const Var u = columns(reshape(weights, {-1, C}));
  Var d = u;
  if (!euclidean_.empty()) {
    const auto De = static_cast<std::int64_t>(euclidean_.size());
    const Var components = reshape(index_select(u, 1, euclidean_columns_), {-1, De, 3});
    const double eps = kEuclideanSmoothing;
    const Var length = sqrt(sum(square(components), {2}) + eps * eps) - eps;
    d = De == num_distances_ ? length : index_select(concat({index_select(u, 1, axis_columns_), length}, 1), 1, order_);
  }
  std::vector<std::int64_t> out_dims(weights.shape().begin(), weights.shape().end());
  out_dims.back() = num_distances_;
  return reshape(d, out_dims);
}

Tensor DistanceMap::operator()(const Tensor& weights) const {
  NoGradGuard constant;
  return (*this)(Var(weights)).value();
}

Var DistanceMap::relative(const Var& weights) const {
  return (*this)(weights) - Var(in_dtype(at_neutral_, weights.dtype()));
}

Tensor DistanceMap::relative(const Tensor& weights) const {
  NoGradGuard constant;
  return relative(Var(weights)).value();
}

DistanceMap DistanceMap::select(const std::vector<std::int64_t>& which) const {
  std::vector<std::int64_t> picked, euclidean;
  for (std::size_t i = 0; i < which.size(); ++i) {
    const std::int64_t k = which[i];
    if (k < 0 || k >= num_distances_) fail("[distance map] distance {} out of range [0, {})", k, num_distances_);
    const bool is_euclidean = std::binary_search(euclidean_.begin(), euclidean_.end(), k);
    if (is_euclidean) euclidean.push_back(static_cast<std::int64_t>(i));
    for (int ax = 0; ax < (is_euclidean ? 3 : 1); ++ax) picked.push_back(first_column_[k] + ax);
  }
  Tensor corrective_basis = correctives_.empty() ? Tensor() : index_select(corrective_basis_, 1, picked);
  return DistanceMap(index_select(offset_, 0, picked), index_select(basis_, 1, picked), std::move(corrective_basis),
                     correctives_, std::move(euclidean), static_cast<std::int64_t>(which.size()));
}

DistanceMap DistanceMap::select_channels(const std::vector<std::int64_t>& channels) const {
  std::vector<std::int64_t> new_index(static_cast<std::size_t>(num_channels()), -1);
  for (std::size_t i = 0; i < channels.size(); ++i) new_index.at(channels[i]) = static_cast<std::int64_t>(i);
  KeptCorrectives kept = keep_correctives(correctives_, new_index);
  Tensor corrective_basis = kept.rows.empty() ? Tensor() : index_select(corrective_basis_, 0, kept.rows);
  return DistanceMap(offset_, index_select(basis_, 0, channels), std::move(corrective_basis),
                     std::move(kept.correctives), euclidean_, num_distances_);
}

DistanceCoefficients DistanceMap::linearisation_at(const Tensor& weights) const {
  const std::int64_t C = num_channels(), D = num_distances_, M = offset_.size(0);
  if (!(weights.shape() == Shape{C})) fail("[distance map] linearisation_at expects weights [{}], got {}", C, weights.shape().str());
  const std::vector<double> w = weights.to_vector();
  const Tensor pose = weights.to(Dtype::f64).reshape({1, C});
  const std::vector<double> d = (*this)(pose).to_vector(), u = [&] {
    NoGradGuard constant;
    return columns(Var(pose)).value().to_vector();
  }();
  // du/dw_c = basis_c + Σ_k (w_b [c = a_k] + w_a [c = b_k]) Q_k, column by column.
  std::vector<double> du = basis_.to_vector();
  if (!correctives_.empty()) {
    const std::vector<double> q = corrective_basis_.to_vector();
    for (std::size_t k = 0; k < correctives_.size(); ++k) {
      const auto [a, b] = correctives_[k];
      for (std::int64_t m = 0; m < M; ++m) {
        du[a * M + m] += w[b] * q[k * M + m];
        du[b * M + m] += w[a] * q[k * M + m];
      }
    }
  }
  std::vector<double> a(C * D);
  for (std::int64_t k = 0; k < D; ++k) {
    const std::int64_t m0 = first_column_[k];
    if (!std::binary_search(euclidean_.begin(), euclidean_.end(), k)) {
      for (std::int64_t c = 0; c < C; ++c) a[c * D + k] = du[c * M + m0];
      continue;
    }
    // d|u|_ε/du = u / sqrt(|u|² + ε²) = u / (|u|_ε + ε)
    const double scale = 1.0 / (d[k] + kEuclideanSmoothing);
    for (std::int64_t c = 0; c < C; ++c)
      for (int ax = 0; ax < 3; ++ax) a[c * D + k] += scale * u[m0 + ax] * du[c * M + m0 + ax];
  }
  return {Tensor::from(d, {D}), Tensor::from(a, {C, D})};
}

}  // namespace mograd
