#include "train/eval/closure.h"

#include <cmath>

#include "tensor/error.h"

namespace mograd {
namespace {

// Two float32 [T, D] distance tracks of the same shape, `column` among their D distances.
void check_distance_tracks(const Tensor& truth, const Tensor& method, std::int64_t column) {
  if (truth.rank() != 2 || !(truth.shape() == method.shape()) || truth.dtype() != Dtype::f32 ||
      method.dtype() != Dtype::f32)
    fail("[closure] expected two float32 [T, D] distance tracks of the same shape, got {} and {}",
         truth.shape().str(), method.shape().str());
  if (column < 0 || column >= truth.shape()[1])
    fail("[closure] column {} is outside the {} distances", column, truth.shape()[1]);
}

}  // namespace

void ClosureCounts::add(const ClosureCounts& o) {
  true_pos += o.true_pos;
  false_neg += o.false_neg;
  false_pos += o.false_pos;
  true_neg += o.true_neg;
}

double ClosureCounts::tpr() const {
  return positives() ? static_cast<double>(true_pos) / static_cast<double>(positives()) : NAN;
}

double ClosureCounts::fpr() const {
  return negatives() ? static_cast<double>(false_pos) / static_cast<double>(negatives()) : NAN;
}

ClosureCounts count_closures(const Tensor& truth, const Tensor& method, std::int64_t column, double threshold_cm) {
  return closure_curve(truth, method, column, {threshold_cm}).front();
}

std::vector<ClosureCounts> closure_curve(const Tensor& truth, const Tensor& method, std::int64_t column,
                                         const std::vector<double>& thresholds) {
  check_distance_tracks(truth, method, column);
  const std::int64_t T = truth.shape()[0], D = truth.shape()[1];
  const float* t = truth.data<float>();
  const float* m = method.data<float>();
  std::vector<ClosureCounts> out(thresholds.size());
  for (std::size_t k = 0; k < thresholds.size(); ++k) {
    ClosureCounts& c = out[k];
    for (std::int64_t i = 0; i < T; ++i) {
      const bool closed = t[i * D + column] < thresholds[k];
      const bool detected = m[i * D + column] < thresholds[k];
      if (closed) (detected ? c.true_pos : c.false_neg)++;
      else (detected ? c.false_pos : c.true_neg)++;
    }
  }
  return out;
}

std::vector<ClosureCounts> closures_by_length(const Tensor& truth, const Tensor& method, std::int64_t column,
                                              double threshold_cm) {
  check_distance_tracks(truth, method, column);
  const std::int64_t T = truth.shape()[0], D = truth.shape()[1];
  const float* t = truth.data<float>();
  const float* m = method.data<float>();
  std::vector<ClosureCounts> out(kClosureLengthBuckets);
  for (std::int64_t i = 0; i < T;) {
    if (!(t[i * D + column] < threshold_cm)) {
      ++i;
      continue;
    }
    std::int64_t end = i;
    while (end < T && t[end * D + column] < threshold_cm) ++end;
    std::size_t k = 0;
    while (k + 1 < kClosureLengthBuckets && end - i >= kClosureLengths[k + 1]) ++k;
    for (; i < end; ++i) (m[i * D + column] < threshold_cm ? out[k].true_pos : out[k].false_neg)++;
  }
  return out;
}

std::int64_t closure_onsets(const Tensor& distances, std::int64_t column, double threshold_cm,
                            std::span<const float> inside) {
  check_distance_tracks(distances, distances, column);
  const std::int64_t T = distances.shape()[0], D = distances.shape()[1];
  if (static_cast<std::int64_t>(inside.size()) != T)
    fail("[closure] {} mask values for a {}-frame distance track", inside.size(), T);
  const float* d = distances.data<float>();
  std::int64_t onsets = 0;
  for (std::int64_t t = 1; t < T; ++t)
    onsets += inside[t] != 0 && d[t * D + column] < threshold_cm && !(d[(t - 1) * D + column] < threshold_cm);
  return onsets;
}

}  // namespace mograd
