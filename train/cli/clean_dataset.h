#pragma once
// `mograd clean` on a dataset: every sequence's noisy track (its clean track when it has
// none) through Cleaner::clean, with the real Δt of its time stamps.
#include <string>

#include "train/data/sequence.h"
#include "train/models/cleaner.h"

namespace mograd {

// Cleans `ds` in place: per sequence, noisy becomes the track that was cleaned and clean
// the cleaner's output, with the dataset's channels the model does not know copied from
// the input unchanged; channels, rig, ids and attributes stay. The model's channels are
// matched to the dataset's by name, case-insensitively, in any order; `where` (the file)
// names the dataset in the error when the dataset lacks some of them. `format` and
// `slices`: the streamed weights' and a frame's threads (Cleaner::clean); `raw`: keep the
// estimate as it is, not clipped to [0, 1].
void clean_dataset(Cleaner& model, Dataset& ds, const std::string& where, WeightFormat format = WeightFormat::f32,
                   int slices = 1, bool raw = false);

}  // namespace mograd
