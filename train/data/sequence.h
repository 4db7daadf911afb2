#pragma once
// In-memory form of a mograd sequence dataset (the HDF5 format of DESIGN.md, read and
// written by train/data/dataset_io.h):
//   /                      attrs: format = "mograd.sequences", version = 1
//   /channels              [C] strings, blendshape names (ARKit names where they exist)
//   /rig/neutral           [V, 3] landmark positions          (optional; needed for distances)
//   /rig/deltas            [C, V, 3] displacement per blendshape
//   /rig/distances         table: name, vertex a, vertex b, axis (x|y|z|e), role (loss|control|control_upper)
//   /rig/correctives       table: channel_a, channel_b (a corrective shape per pair; optional)
//   /rig/corrective_deltas [K, V, 3] displacement per corrective (with /rig/correctives)
//   /sequences/<id>/clean  [T, C] float32 ground truth
//   /sequences/<id>/noisy  [T, C] float32 tracker-like input          (optional)
//   /sequences/<id>/time   [T] float64 seconds (or attr fps for uniform sampling)
//   /sequences/<id>/visemes [T] int8 class per frame                   (optional)
//   /sequences/<id>        attrs: subject, fps, split (train|val|test), group
//
// As stored (what h5py users see):
//   - format and version are root attributes: a string and an integer.
//   - /channels and every string column are 1-D variable-length UTF-8 string datasets
//     (h5py: `f["channels"].asstr()[()]`); fixed-length strings are accepted on reading.
//   - /rig/distances is a group of parallel 1-D datasets, one per column, one row per
//     distance: name (str), vertex_a (int64), vertex_b (int64), axis (str "x"|"y"|"z"|"e"),
//     role (str "loss"|"control"|"control_upper"). In h5py: `zip(*(d[k][()] for k in ("name", ...)))`.
//     /rig/neutral may be absent only when there are no distances.
//   - /rig/correctives is a group of two int64 columns, channel_a and channel_b (indices into
//     /channels, distinct), one row per corrective; /rig/corrective_deltas [K, V, 3] float32
//     holds their shapes. A file without them is a linear rig (positions linear in the weights).
//   - clean and noisy are float32 (float64 is accepted and converted on reading); time is
//     float64 (float32 accepted); visemes is int8 (any integer type accepted if it fits).
//   - time may be absent when the sequence has attribute fps: then t[i] = i / fps. When fps
//     is absent, Sequence::fps becomes the mean rate of the time stamps, (T − 1)/(t_last − t0).
//   - subject, split and group are string attributes, read as "" when absent; a present
//     split must be train, val or test (or "").
//   - Sequences are read in the sorted order of their ids.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tensor/tensor.h"

namespace mograd {

// One inter-vertex distance of the rig: d = (p_b − p_a)[axis], or the length |p_b − p_a|.
// Neither is linear in the weights once the rig has correctives or the distance is Euclidean.
struct RigDistance {
  std::string name;
  std::int64_t vertex_a = 0, vertex_b = 0;
  // 'x', 'y' or 'z': (p_b − p_a) along that axis; 'e': the Euclidean length |p_b − p_a|
  // (smoothed at 0, see train/face/distance_map.h)
  char axis = 'y';
  // "loss" (the 6 loss distances), "control" (the thesis's 8 controls) or "control_upper"
  // (mograd's brow heights for the upper-face network, which the thesis leaves unnamed)
  std::string role;
};

// A corrective shape for a pair of channels: its displacement is added with the weight
// w_a · w_b (the whole of it when both channels are at 1).
struct RigCorrective {
  std::int64_t channel_a = 0, channel_b = 0;  // indices into the dataset's channels
};

struct RigData {
  Tensor neutral;  // [V, 3] float32, centimetres
  Tensor deltas;   // [C, V, 3] float32, displacement per unit weight of each blendshape
  std::vector<RigDistance> distances;
  std::vector<RigCorrective> correctives;  // empty: a linear rig
  Tensor corrective_deltas;                // [K, V, 3] float32 (K = correctives.size()), or undefined when K = 0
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
