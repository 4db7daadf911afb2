#pragma once
// One take open in the editor: the animation as read, in the editing model's channels, the
// columns it came with (so that a save writes every column the input had), and the edit
// history. A state is the control curves and the animation together, because a fill or a
// clean changes the animation directly and an edit of the controls regenerates it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tensor/tensor.h"
#include "train/data/csv.h"
#include "train/data/sequence.h"

namespace mograd::serve {

struct TakeState {
  Tensor controls;  // [T, D] float32, every rig distance (cm)
  Tensor weights;   // [T, C] float32, the model's channels
};

// Where a take came from, for saving it back.
struct TakeSource {
  std::string path;                   // as the user named it (relative to the served root)
  std::string file, seq;              // the file read and the sequence asked for (reload reads them again)
  bool trusted = false;               // named on the command line, not by the page (may be outside the root)
  Sequence sequence;                  // time, fps, noisy track and visemes (model channels)
  std::optional<RigData> rig;         // a dataset's rig, when its channels are the model's
  CsvLayout csv_layout = CsvLayout::plain;  // the CSV layout read (plain for datasets)
  double start_seconds = 0;           // Live Link Face: the first timecode
  // CSV columns the model does not animate (head and eye rotations, say), and their values.
  std::vector<std::string> extra_columns;
  Tensor extra_values;                // [T, extra_columns.size()] or undefined
  // Channels of the model a CSV has no column for (read as 0): the page says so.
  std::vector<std::string> missing_channels;
};

class EditorTake {
 public:
  EditorTake(TakeSource source, TakeState original);

  const TakeSource& source() const { return source_; }
  const TakeState& original() const { return original_; }
  const TakeState& current() const { return current_; }
  std::int64_t frames() const { return current_.weights.shape()[0]; }
  std::size_t undo_depth() const { return undo_.size(); }
  std::size_t redo_depth() const { return redo_.size(); }

  // Makes `next` current and remembers the one it replaces (and forgets what redo held).
  void commit(TakeState next);
  bool undo();  // false when there is nothing to undo
  bool redo();
  // The file read again: `source` and `state` become the take as read (the original, which
  // Reset goes back to) and, as one undo step, the current state, so that undo brings back
  // the edits a reload replaced. `state` has the take's frame count.
  void reload(TakeSource source, TakeState state);

 private:
  TakeSource source_;
  TakeState original_, current_;
  std::vector<TakeState> undo_, redo_;
};

// Reads a take for a model animating `channels`: a mograd dataset (`seq` picks the sequence
// when it holds several) or a CSV (Live Link Face or plain). Errors name the file and say
// what does not fit (a channel the dataset lacks, a CSV with none of the model's columns).
TakeSource read_take_source(const std::string& file, const std::string& shown_name, const std::string& seq,
                            const std::vector<std::string>& channels);

// Writes `weights` [T, C] (the model's `channels`) with the source's time: "h5" a mograd
// dataset, "csv" plain CSV, "llf" the Live Link Face layout; CSVs keep the source's extra
// columns. Atomic (a temporary file renamed over the target).
void write_take(const std::string& file, const std::string& format, const TakeSource& source, const Tensor& weights,
                const std::vector<std::string>& channels);

}  // namespace mograd::serve
