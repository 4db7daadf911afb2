#pragma once
// `mograd clean` on CSV: rows go through the streaming cleaner one at a time, each written
// as soon as it is cleaned, in the input's layout and columns — the model's channels
// replaced, every other cell (time, BlendshapeCount, head and eye rotations, columns the
// model does not know) kept byte for byte. One path for a whole file and a live stream, so
// the two give the same numbers.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "train/data/csv_rows.h"
#include "train/models/cleaner_stream.h"

namespace mograd {

// The header of a CSV for `model`: read_csv_header against the model's channels (matched
// case-insensitively, in any order). Throws naming every channel the model needs that no
// column holds.
CsvHeader read_csv_header_for(CsvLineReader& reader, const Cleaner& model);

class CsvRowCleaner {
 public:
  // `fps`: the rate of Live Link Face timecodes (unused for plain CSV, whose time column is
  // in seconds); `format` and `slices`: the streamed weights' and a frame's threads
  // (CleanerStream); `raw`: write the estimate as it is, not clipped to [0, 1].
  CsvRowCleaner(Cleaner& model, CsvHeader header, double fps, WeightFormat format = WeightFormat::f32, int slices = 1,
                bool raw = false);
  // Data line `text` (line number `line`) with the model's channels cleaned, no newline.
  // Throws as import_csv does on a malformed row or a time that does not increase, and
  // naming the frame and channel when the model's estimate is not finite.
  std::string clean(std::string_view text, std::int64_t line);
  const CsvHeader& header() const { return header_; }

 private:
  CsvHeader header_;
  CsvClock clock_;
  CleanerStream stream_;
  std::vector<std::string> channels_;  // the model's, for errors
  CsvRow row_;
  std::vector<float> cleaned_;
  bool raw_;
  double previous_seconds_ = 0;
};

// Cleans the lines left in `reader` (the header already read), skipping blank ones, and
// hands each row, newline included, to `emit` as soon as it is made. Returns the row count.
std::int64_t clean_csv_rows(CsvLineReader& reader, CsvRowCleaner& cleaner,
                            const std::function<void(std::string_view)>& emit);

}  // namespace mograd
