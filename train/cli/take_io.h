#pragma once
// A take that `mograd edit` and `mograd inpaint` read, change and write back: one sequence of
// a dataset or a CSV (Live Link Face or plain), with every channel the input holds, the
// model's channels found in it by name, and written back in the input's form — a CSV in its
// layout with every channel it had, a dataset with its channels and rig.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "train/data/csv.h"
#include "train/data/sequence.h"

namespace mograd {

struct Take {
  Sequence sequence;                  // every channel of the input
  std::vector<std::string> channels;  // the input's channel names
  std::optional<RigData> rig;         // a dataset's rig, kept in a dataset output
  CsvLayout layout = CsvLayout::plain;
  std::vector<std::int64_t> columns;  // per model channel, its column in sequence.clean
  Sequence model_view;                // time, clean (and noisy, visemes) in the model's channels and order
};

bool is_csv_path(const std::string& path);

// Sequence `id` of `ds` (read from `where`), or with `id` empty its only sequence; the error
// lists the ids when there is no such sequence, or several to choose from.
const Sequence& pick_sequence(const Dataset& ds, const std::string& id, const std::string& where);

// A CSV take (Live Link Face or plain) as a one-sequence dataset of the built-in rig, as
// `mograd import` makes it: the rig's channels (0 where the file has no column), the id the
// file's stem. `details` receives what the import found (skipped columns, the rate's source).
Dataset csv_as_dataset(const std::string& path, const CsvImportOptions& options = {}, CsvImportResult* details = nullptr);

// What any command that reads a take or a corpus accepts: a dataset, or a CSV as csv_as_dataset reads it.
Dataset read_dataset_or_csv(const std::string& path);

// The index of `channel` in `names`, matched case-insensitively, or -1.
std::int64_t channel_column(const std::vector<std::string>& names, const std::string& channel);

// Reads `path`: a CSV (its timecodes kept as they are, so that the output's match the
// input's), or the sequence `seq` of a dataset — which may be left empty when the dataset
// holds one. Every channel of `model_channels` must be there (matched case-insensitively);
// `what` names the command's job in errors ("edit", "inpaint").
Take read_take(const std::string& path, const std::string& seq, const std::vector<std::string>& model_channels,
               const char* what);

// `take` with the model's channels replaced by `values` [T, model channels] and no noisy
// track (a tracker's track would not match the new animation).
Sequence with_model_channels(const Take& take, const Tensor& values);

// Writes `sequence` (of take's channels) to `path`: a CSV in `layout` (default: the take's),
// or a one-sequence dataset with the take's channels and rig.
void write_take(const std::string& path, const Take& take, Sequence sequence,
                std::optional<CsvLayout> layout = std::nullopt);

}  // namespace mograd
