#include "train/serve/editor_take.h"

#include <algorithm>
#include <filesystem>

#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/data/dataset_io.h"

namespace mograd::serve {

EditorTake::EditorTake(TakeSource source, TakeState original)
    : source_(std::move(source)), original_(original), current_(std::move(original)) {}

void EditorTake::commit(TakeState next) {
  undo_.push_back(std::move(current_));
  current_ = std::move(next);
  redo_.clear();
}

bool EditorTake::undo() {
  if (undo_.empty()) return false;
  redo_.push_back(std::move(current_));
  current_ = std::move(undo_.back());
  undo_.pop_back();
  return true;
}

bool EditorTake::redo() {
  if (redo_.empty()) return false;
  undo_.push_back(std::move(current_));
  current_ = std::move(redo_.back());
  redo_.pop_back();
  return true;
}

void EditorTake::reload(TakeSource source, TakeState state) {
  source_ = std::move(source);
  original_ = state;
  commit(std::move(state));
}

namespace {

TakeSource read_dataset_take(const std::string& file, const std::string& shown, const std::string& seq,
                             const std::vector<std::string>& channels) {
  Dataset ds = read_dataset(file);
  std::vector<Sequence>& seqs = ds.sequences;
  if (seqs.empty()) fail("[serve] {}: no sequence to edit", shown);
  if (seq.empty() && seqs.size() > 1)
    fail("[serve] {}: {} sequences; name one (mograd info lists them; --seq, or 'seq' when opening)", shown, seqs.size());
  const auto it = seq.empty() ? seqs.begin() : std::find_if(seqs.begin(), seqs.end(), [&](const Sequence& s) { return s.id == seq; });
  if (it == seqs.end()) fail("[serve] {}: no sequence '{}' (mograd info lists them)", shown, seq);
  std::vector<std::int64_t> columns;
  for (const std::string& c : channels) {
    const auto at = std::find(ds.channels.begin(), ds.channels.end(), c);
    if (at == ds.channels.end()) fail("[serve] {}: no channel '{}', which the editing model animates", shown, c);
    columns.push_back(at - ds.channels.begin());
  }
  TakeSource s;
  s.path = shown;
  s.sequence = *it;
  s.sequence.clean = index_select(s.sequence.clean, 1, columns);
  if (s.sequence.noisy.defined()) s.sequence.noisy = index_select(s.sequence.noisy, 1, columns);
  if (ds.rig && ds.channels == channels) s.rig = ds.rig;
  return s;
}

TakeSource read_csv_take(const std::string& file, const std::string& shown, const std::vector<std::string>& channels) {
  CsvImportResult r = import_csv(file, channels);
  TakeSource s;
  s.path = shown;
  s.sequence = std::move(r.sequence);
  s.csv_layout = r.layout;
  s.start_seconds = r.start_seconds;
  s.missing_channels = r.missing_channels;
  // The columns the model does not animate are read again, as channels of their own, so
  // that a save gives them back unchanged.
  if (!r.unknown_columns.empty()) {
    s.extra_columns = r.unknown_columns;
    s.extra_values = import_csv(file, s.extra_columns).sequence.clean;
  }
  return s;
}

}  // namespace

TakeSource read_take_source(const std::string& file, const std::string& shown, const std::string& seq,
                            const std::vector<std::string>& channels) {
  TakeSource s = std::filesystem::path(file).extension() == ".csv" ? read_csv_take(file, shown, channels)
                                                                    : read_dataset_take(file, shown, seq, channels);
  s.file = file;
  s.seq = seq;
  return s;
}

void write_take(const std::string& file, const std::string& format, const TakeSource& source, const Tensor& weights,
                const std::vector<std::string>& channels) {
  Sequence out = source.sequence;
  out.noisy = Tensor();  // the edited animation replaces the take; a tracker track would not match it
  out.clean = weights;
  if (format == "h5") {
    Dataset ds;
    ds.channels = channels;
    ds.rig = source.rig;
    ds.sequences.push_back(std::move(out));
    write_dataset(file, ds);
    return;
  }
  std::vector<std::string> all = channels;
  if (source.extra_values.defined()) {
    all.insert(all.end(), source.extra_columns.begin(), source.extra_columns.end());
    out.clean = concat({weights, source.extra_values}, 1);
  }
  CsvExportOptions opts;
  opts.layout = format == "llf" ? CsvLayout::live_link_face : CsvLayout::plain;
  opts.start_seconds = source.start_seconds;
  export_csv(file, out, all, opts);
}

}  // namespace mograd::serve
