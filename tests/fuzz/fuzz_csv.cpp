// libFuzzer target: the CSV importer (train/data/csv.h, Live Link Face and plain layouts,
// /work/shared/formats/LIVELINKFACE.md) on raw text, read as a whole file and as a live
// stream (replay.h, replay_csv). CSV is text, so the input *is* the file, byte for byte, and
// the seeds (corpus/csv) are ordinary CSV files, valid and near-valid.
// A mograd::Error is the expected outcome for bad text; anything else is a bug.
#include <cstdint>
#include <string_view>

#include "tests/fuzz/replay.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)mograd::fuzz::replay_csv(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
