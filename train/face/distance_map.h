#pragma once
// DistanceMap: some of a rig's distances as exact functions of the blendshape weights,
// computed without the full landmark positions. A distance reads only u = p_b − p_a, and
//
//   u(w) = (n_b − n_a) + Σ_c w_c (Δ_c,b − Δ_c,a) + Σ_k w_{a_k} w_{b_k} (Δ^corr_k,b − Δ^corr_k,a)
//
// so the map keeps the components of u its distances read ("columns": one for an axis
// distance, all three for a Euclidean one) and evaluates them as one GEMM over the channels
// plus one over the pair products of the correctives. An axis distance is its column; a
// Euclidean one is the smoothed length
//
//   |u|_ε = sqrt(|u|² + ε²) − ε,   ε = kEuclideanSmoothing (0.01 cm)
//
// 0 at u = 0, within ε of |u| everywhere, and smooth (first and second derivatives exist at
// u = 0, which the WGAN-GP penalty's double backward through the critic's distance inputs
// needs). Columns are stored in distance order (an axis distance's one, a Euclidean one's x,
// y, z), so a map is self-contained in three tensors and two index lists, as a checkpoint
// stores it. A linear map (d = d0 + w · a) is the special case of a rig without
// correctives whose distances are all axis ones: old checkpoints load as one.
#include <cstdint>
#include <utility>
#include <vector>

#include "autograd/var.h"
#include "tensor/tensor.h"
#include "train/data/sequence.h"

namespace mograd {

inline constexpr double kEuclideanSmoothing = 0.01;  // cm

// |u|_ε from |u|² (what the Var form computes, for the reference and the linearisation).
double smoothed_length(double squared_length);
// The component an axis distance reads: 'x' → 0, 'y' → 1, 'z' → 2; anything else throws
// (a Euclidean distance, 'e', reads all three).
int axis_component(char axis);

// The correctives of a rig whose channel c becomes channel new_index[c] (−1: dropped): those
// with both channels kept, renumbered, and the rows of the corrective table they come from.
struct KeptCorrectives {
  std::vector<RigCorrective> correctives;
  std::vector<std::int64_t> rows;
};
KeptCorrectives keep_correctives(const std::vector<RigCorrective>& correctives, const std::vector<std::int64_t>& new_index);

// d = d0 + w · a: a map's exact linearisation at one pose (the Jacobian there).
struct DistanceCoefficients {
  Tensor d0;  // [D] float32, the distances at the pose
  Tensor a;   // [C, D] float32, d(distance) / d(weight) at the pose
};

class DistanceMap {
 public:
  DistanceMap() = default;  // no channels, no distances
  // The distances `which` (indices into `distances`) of a rig given by its parts (RigData's
  // shapes: neutral [V, 3], deltas [C, V, 3], corrective_deltas [K, V, 3] or undefined).
  DistanceMap(const Tensor& neutral, const Tensor& deltas, const std::vector<RigCorrective>& correctives,
              const Tensor& corrective_deltas, const std::vector<RigDistance>& distances,
              const std::vector<std::int64_t>& which);
  // The parts themselves (as a checkpoint stores them): offset [M], basis [C, M],
  // corrective_basis [K, M] (undefined when K = 0), the K channel pairs, and which distances
  // are Euclidean (ascending); M = D + 2 · (number of Euclidean distances).
  DistanceMap(Tensor offset, Tensor basis, Tensor corrective_basis, std::vector<RigCorrective> correctives,
              std::vector<std::int64_t> euclidean, std::int64_t num_distances);
  // d = d0 + w · a (d0 [D], a [C, D]): the linear rig of an old checkpoint.
  static DistanceMap linear(Tensor d0, Tensor a);

  std::int64_t num_channels() const { return basis_.defined() ? basis_.size(0) : 0; }
  std::int64_t num_distances() const { return num_distances_; }
  bool is_linear() const { return correctives_.empty() && euclidean_.empty(); }

  // weights [..., C] → distances [..., D], in the weights' dtype (float32 or float64).
  Tensor operator()(const Tensor& weights) const;
  // The same, differentiable in the weights to any order.
  Var operator()(const Var& weights) const;
  // d(0) [D] float32: the distances at the neutral face.
  const Tensor& at_neutral() const { return at_neutral_; }
  // d(w) − d(0), the distances relative to the neutral face (w · a on a linear rig): the
  // critic's distance inputs and the controls guidance of ch. 6.
  Tensor relative(const Tensor& weights) const;
  Var relative(const Var& weights) const;
  // The map restricted to (and reordered as) distances `which` (indices into this map's).
  DistanceMap select(const std::vector<std::int64_t>& which) const;
  // The map of weights over `channels` (indices into this map's), the other channels held at
  // 0: exact where they do not move these distances (a correctives with one of them weighs 0).
  DistanceMap select_channels(const std::vector<std::int64_t>& channels) const;
  // d0 and the Jacobian at `weights` [C]: exact, but only a linear map near that pose.
  DistanceCoefficients linearisation_at(const Tensor& weights) const;

  const Tensor& offset() const { return offset_; }
  const Tensor& basis() const { return basis_; }
  const Tensor& corrective_basis() const { return corrective_basis_; }
  const std::vector<RigCorrective>& correctives() const { return correctives_; }
  const std::vector<std::int64_t>& euclidean() const { return euclidean_; }

 private:
  void index_columns();  // the column lists below, from euclidean_ and num_distances_
  Var columns(const Var& weights) const;  // [N, C] → u's columns [N, M]

  Tensor offset_, basis_, corrective_basis_, at_neutral_;
  std::vector<RigCorrective> correctives_;
  std::vector<std::int64_t> euclidean_;
  std::int64_t num_distances_ = 0;
  // Derived: each distance's first column; the columns of the axis distances, then the
  // Euclidean ones' (x, y, z each); and where each distance sits in [axis…, Euclidean…].
  std::vector<std::int64_t> first_column_, axis_columns_, euclidean_columns_, order_;
  std::vector<std::int64_t> pair_a_, pair_b_;
};

}  // namespace mograd
