#pragma once
// In-memory form of a mograd sequence dataset (the HDF5 format of DESIGN.md, read and
// written by train/data/dataset_io.h):
//   /                      attrs: format = "mograd.sequences", version = 1
//   /channels              [C] strings, blendshape names (ARKit names where they exist)
//   /rig/neutral           [V, 3] landmark positions          (optional; needed for distances)
//   /rig/deltas            [C, V, 3] displacement per blendshape
//   /rig/distances         table: name, vertex a, vertex b, axis (x|y|z), role (loss|control)
//   /sequences/<id>/clean  [T, C] float32 ground truth
//   /sequences/<id>/noisy  [T, C] float32 tracker-like input          (optional)
//   /sequences/<id>/time   [T] float64 seconds (or attr fps for uniform sampling)
//   /sequences/<id>/visemes [T] int8 class per frame                   (optional)
//   /sequences/<id>        attrs: subject, fps, split (train|val|test), group
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

// One inter-vertex distance of the rig, projected on an axis: d = (p_b − p_a)[axis], which
// is linear in the blendshape weights on a delta rig.
struct RigDistance {
  std::string name;
  std::int64_t vertex_a = 0, vertex_b = 0;
  char axis = 'y';           // 'x', 'y' or 'z'
  std::string role;          // "loss" (the 6 loss distances) or "control" (the 8 controls)
};

struct RigData {
  Tensor neutral;  // [V, 3] float32, centimetres
  Tensor deltas;   // [C, V, 3] float32, displacement per unit weight of each blendshape
  std::vector<RigDistance> distances;
};

struct Sequence {
  std::string id;
  std::string subject;
  std::string split;  // "train", "val" or "test"
  std::string group;  // free-form (e.g. "speech", "performance")
  double fps = 0.0;   // nominal frame rate (the time stamps are authoritative)
  Tensor time;        // [T] float64 seconds, strictly increasing
  Tensor clean;       // [T, C] float32
  Tensor noisy;       // [T, C] float32, or undefined
  std::vector<std::int8_t> visemes;  // [T] class per frame, or empty

  std::int64_t frames() const { return clean.defined() ? clean.shape()[0] : 0; }
};

struct Dataset {
  std::vector<std::string> channels;
  std::optional<RigData> rig;
  std::vector<Sequence> sequences;
};

}  // namespace mograd
