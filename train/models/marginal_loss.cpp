#include "train/models/marginal_loss.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include "autograd/ops.h"
#include "train/models/inpaint_gan.h"

namespace mograd {
namespace {

constexpr double kVarianceFloor = 1e-4;  // a feature the truth holds still weighs as one that moves a little
constexpr int kMarginalDifferences = 2;  // steps and their changes (marginal_loss.h)

// The flat row indices b·T + t of the frames that are erased and real.
std::vector<std::int64_t> erased_rows(const Tensor& mask, const Tensor& valid) {
  const std::vector<double> m = mask.to_vector(), v = valid.defined() ? valid.to_vector() : std::vector<double>();
  std::vector<std::int64_t> rows;
  for (std::size_t r = 0; r < m.size(); ++r)
    if (m[r] != 0 && (v.empty() || v[r] != 0)) rows.push_back(static_cast<std::int64_t>(r));
  return rows;
}

// features [R, K] and truth the same: the mean over k of the sorted squared differences over
// `rows`, each over the truth's variance there.
Var sorted_distance(const Var& features, const Tensor& truth, const std::vector<std::int64_t>& rows) {
  const std::int64_t K = features.shape()[1];
  const auto M = static_cast<std::int64_t>(rows.size());
  const std::vector<double> f = features.value().to_vector(), x = truth.to_vector();
  std::vector<std::int64_t> gather(static_cast<std::size_t>(K * M));
  std::vector<double> target(static_cast<std::size_t>(K * M)), weight(static_cast<std::size_t>(K * M));
  std::vector<std::int64_t> order(static_cast<std::size_t>(M));
  std::vector<double> truth_values(static_cast<std::size_t>(M));
  for (std::int64_t k = 0; k < K; ++k) {
    double mean = 0;
    for (std::int64_t i = 0; i < M; ++i) {
      truth_values[i] = x[rows[i] * K + k];
      mean += truth_values[i];
    }
    mean /= static_cast<double>(M);
    double variance = 0;
    for (double value : truth_values) variance += (value - mean) * (value - mean);
    variance /= static_cast<double>(M);
    std::sort(truth_values.begin(), truth_values.end());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::int64_t a, std::int64_t b) { return f[rows[a] * K + k] < f[rows[b] * K + k]; });
    for (std::int64_t i = 0; i < M; ++i) {
      const auto at = static_cast<std::size_t>(k * M + i);
      gather[at] = rows[order[i]] * K + k;
      target[at] = truth_values[i];
      weight[at] = 1.0 / ((variance + kVarianceFloor) * static_cast<double>(K * M));
    }
  }
  const Var sorted = index_select(reshape(features, {-1}), 0, gather);
  const Dtype dtype = features.value().dtype();
  const Tensor t = Tensor::from(target, {K * M}, dtype), w = Tensor::from(weight, {K * M}, dtype);
  return sum(square(sorted - Var(t)) * Var(w));
}

// Of the rows b·T + t in `rows`, the steps F[t] − F[t−1] whose two frames are both there, as
// rows b·(T − 1) + t − 1 of steps_of's [B, T − 1, K]; applied to those with T − 1, the
// steps' changes whose three frames are.
std::vector<std::int64_t> step_rows(const std::vector<std::int64_t>& rows, std::int64_t T) {
  std::vector<std::int64_t> steps;
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i] == rows[i - 1] + 1 && rows[i] % T != 0) steps.push_back(rows[i] - rows[i] / T - 1);
  return steps;
}

Var steps_of(const Var& x) {
  const std::int64_t T = x.shape()[1];
  return slice(x, 1, 1, T) - slice(x, 1, 0, T - 1);
}

}  // namespace

Var marginal_loss(const Var& fill, const Tensor& truth, const Tensor& mask, const DistanceMap& loss_distances,
                  const Tensor& valid) {
  std::vector<std::int64_t> rows = erased_rows(mask, valid);
  if (rows.empty()) return sum(fill) * 0.0;
  Var features = critic_input(fill, loss_distances);  // [B, T, K]
  Tensor truth_features = critic_input(Var(truth), loss_distances).value();
  const std::int64_t B = features.shape()[0], K = features.shape()[2];
  std::int64_t T = features.shape()[1];
  Var loss = sorted_distance(reshape(features, {B * T, K}), truth_features.reshape({B * T, K}), rows);
  // Then the steps, then the steps' changes, each on the rows whose frames are all erased.
  for (int order = 1; order <= kMarginalDifferences; ++order) {
    rows = step_rows(rows, T);
    if (rows.empty()) break;
    features = steps_of(features);
    truth_features = steps_of(Var(truth_features)).value();
    --T;
    loss = loss + sorted_distance(reshape(features, {B * T, K}), truth_features.reshape({B * T, K}), rows);
  }
  return loss;
}

}  // namespace mograd
