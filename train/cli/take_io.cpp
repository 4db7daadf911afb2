#include "train/cli/take_io.h"

#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tensor/error.h"
#include "tensor/ops_shape.h"
#include "train/data/csv_rows.h"
#include "train/data/dataset_io.h"
#include "train/face/rig.h"

namespace mograd {
namespace {

// Every channel of the CSV: the model's, then the columns it does not know (head and eye
// rotations, other blendshapes), so that a CSV output keeps them.
void read_csv_take(Take& take, const std::string& path, const std::vector<std::string>& model_channels) {
  CsvImportOptions opts;
  opts.zero_time = false;
  CsvImportResult first = import_csv(path, model_channels, opts);
  if (!first.missing_channels.empty())
    fail("{}: no column for {}, which the model animates", path, csv_join(first.missing_channels));
  take.channels = model_channels;
  take.channels.insert(take.channels.end(), first.unknown_columns.begin(), first.unknown_columns.end());
  CsvImportResult all = first.unknown_columns.empty() ? std::move(first) : import_csv(path, take.channels, opts);
  take.sequence = std::move(all.sequence);
  take.layout = all.layout;
}

void read_dataset_take(Take& take, const std::string& path, const std::string& seq, const char* what) {
  Dataset ds = read_dataset(path);
  if (ds.sequences.empty()) fail("{}: no sequence to {}", path, what);
  take.sequence = pick_sequence(ds, seq, path);
  take.channels = std::move(ds.channels);
  take.rig = std::move(ds.rig);
}

}  // namespace

std::int64_t channel_column(const std::vector<std::string>& names, const std::string& channel) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (csv_lower(names[i]) == csv_lower(channel)) return static_cast<std::int64_t>(i);
  return -1;
}

bool is_csv_path(const std::string& path) {
  return csv_lower(std::filesystem::path(path).extension().string()) == ".csv";
}

const Sequence& pick_sequence(const Dataset& ds, const std::string& id, const std::string& where) {
  if (id.empty() && ds.sequences.size() == 1) return ds.sequences[0];
  for (const Sequence& s : ds.sequences)
    if (!id.empty() && s.id == id) return s;
  if (ds.sequences.empty()) fail("{}: the file has no sequences", where);
  constexpr std::size_t kShown = 8;
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < std::min(kShown, ds.sequences.size()); ++i) ids.push_back(ds.sequences[i].id);
  const std::string more =
      ds.sequences.size() > kShown ? fmt::format(", ... ({} in all; mograd info lists them)", ds.sequences.size()) : "";
  if (id.empty())
    fail("{}: {} sequences; choose one with --seq: {}{}", where, ds.sequences.size(), fmt::join(ids, ", "), more);
  fail("{}: no sequence '{}'; sequences: {}{}", where, id, fmt::join(ids, ", "), more);
}

Dataset csv_as_dataset(const std::string& path, const CsvImportOptions& options, CsvImportResult* details) {
  const Rig rig = standard_rig();
  CsvImportResult r = import_csv(path, rig.channel_names(), options);
  Dataset ds;
  ds.channels = rig.channel_names();
  ds.rig = rig.to_data();
  ds.sequences.push_back(std::move(r.sequence));
  ds.sequences.back().id = std::filesystem::path(path).stem().string();
  if (details) *details = std::move(r);
  return ds;
}

Dataset read_dataset_or_csv(const std::string& path) { return is_csv_path(path) ? csv_as_dataset(path) : read_dataset(path); }

Take read_take(const std::string& path, const std::string& seq, const std::vector<std::string>& model_channels,
               const char* what) {
  Take take;
  if (is_csv_path(path)) {
    if (!seq.empty()) fail("--seq {}: {} is a CSV, one take; --seq picks a sequence of a dataset", seq, path);
    read_csv_take(take, path, model_channels);
  } else {
    read_dataset_take(take, path, seq, what);
  }
  for (const std::string& c : model_channels) {
    const std::int64_t col = channel_column(take.channels, c);
    if (col < 0) fail("{}: no channel '{}', which the model animates", path, c);
    take.columns.push_back(col);
  }
  Sequence& v = take.model_view;
  v.id = take.sequence.id;
  v.time = take.sequence.time;
  v.fps = take.sequence.fps;
  v.clean = index_select(take.sequence.clean, 1, take.columns);
  if (take.sequence.noisy.defined()) v.noisy = index_select(take.sequence.noisy, 1, take.columns);
  v.visemes = take.sequence.visemes;
  return take;
}

Sequence with_model_channels(const Take& take, const Tensor& values) {
  Sequence s = take.sequence;
  s.clean = s.clean.clone();
  s.noisy = Tensor();
  const std::int64_t T = s.clean.shape()[0], C = s.clean.shape()[1], N = values.shape()[1];
  if (values.shape()[0] != T || N != static_cast<std::int64_t>(take.columns.size()))
    fail("[take] internal: {} values for a take of {} frames and {} model channels", values.shape().str(), T,
         take.columns.size());
  float* out = s.clean.data<float>();
  const float* v = values.data<float>();
  for (std::int64_t t = 0; t < T; ++t)
    for (std::int64_t n = 0; n < N; ++n) out[t * C + take.columns[n]] = v[t * N + n];
  return s;
}

void write_take(const std::string& path, const Take& take, Sequence sequence, std::optional<CsvLayout> layout) {
  if (is_csv_path(path)) {
    CsvExportOptions opts;
    opts.layout = layout.value_or(take.layout);
    opts.fps = sequence.fps;
    export_csv(path, sequence, take.channels, opts);
    return;
  }
  Dataset out;
  out.channels = take.channels;
  out.rig = take.rig;
  out.sequences.push_back(std::move(sequence));
  write_dataset(path, out);
}

}  // namespace mograd
