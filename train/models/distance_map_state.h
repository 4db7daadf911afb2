#pragma once
// A DistanceMap as a model file keeps it, so that the model measures controls on the
// character it was trained on without the dataset: three buffers
//   distance_offset [M], distance_basis [C, M], distance_corrective_basis [K, M] (K > 0 only)
// and two config entries
//   <prefix>distance_euclidean    the Euclidean distances, indices ("3,7")
//   <prefix>distance_correctives  the correctives' channel pairs ("0:1,0:2")
// Models written before the rig was nonlinear hold buffers distance_d0 [D] and distance_a
// [C, D] and neither entry: they load as the linear map they are.
#include <map>
#include <string>

#include "layers/module.h"
#include "train/face/distance_map.h"

namespace mograd {

void write_distance_map_config(const DistanceMap& map, const std::string& prefix, std::map<std::string, std::string>& config);
StateDict distance_map_buffers(const DistanceMap& map);  // the buffers above, by name

// The map of a model file's config and weights (either form); `where` names the file in errors.
DistanceMap read_distance_map(const std::map<std::string, std::string>& config, const std::string& prefix,
                              const StateDict& weights, const std::string& where);

// `weights` with an old model's distance_d0 / distance_a under today's buffer names (what
// a module built from read_distance_map's map registers); other weights are left as they are.
StateDict with_current_distance_names(StateDict weights);

}  // namespace mograd
