#pragma once
// A user's takes on a given channel list, whatever file they come in: a Live Link Face or
// plain CSV (train/data/csv.h) is one take; a mograd dataset gives each of its sequences'
// clean tracks. Channels are matched by name, case-insensitively; channels a file lacks are 0.
// Used where real captures stand beside a corpus (`mograd eval corpus --real`, `mograd synth
// --from`).
#include <string>
#include <vector>

#include "train/data/sequence.h"

namespace mograd {

// Each take as a Sequence: id (the CSV's stem, or the dataset's sequence id), time, clean
// [T, channels], fps. `fps`: a Live Link Face CSV's capture rate (0: told from its timecodes).
// Throws mograd::Error naming the file when it is malformed or matches none of `channels`.
std::vector<Sequence> read_takes(const std::string& path, const std::vector<std::string>& channels, double fps = 0);

}  // namespace mograd
