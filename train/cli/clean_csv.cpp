#include "train/cli/clean_csv.h"

#include <utility>

#include "tensor/error.h"
#include "train/data/finite_frames.h"

namespace mograd {

CsvHeader read_csv_header_for(CsvLineReader& reader, const Cleaner& model) {
  CsvHeader h = read_csv_header(reader, model.config().channels, {});
  if (!h.missing_channels.empty())
    fail("[clean] {}:{}: the model needs {} channel{} that no column holds: {} (the header has {})", h.name, h.line,
         h.missing_channels.size(), h.missing_channels.size() == 1 ? "" : "s", csv_join(h.missing_channels),
         csv_join(h.columns, 6));
  return h;
}

CsvRowCleaner::CsvRowCleaner(Cleaner& model, CsvHeader header, double fps, WeightFormat format, int slices, bool raw)
    : header_(std::move(header)),
      clock_(header_, fps),
      stream_(model, format, slices),
      channels_(model.config().channels),
      raw_(raw) {}

std::string CsvRowCleaner::clean(std::string_view text, std::int64_t line) {
  parse_csv_row(header_, text, line, &clock_, row_);
  // The clock has checked that time increases; the first frame's Δt is not used.
  const double dt = stream_.frames() == 0 ? 0.0 : row_.time.seconds - previous_seconds_;
  previous_seconds_ = row_.time.seconds;
  const std::span<const float> estimate = stream_.step(row_.values, dt);
  // Before the clip, which would turn an infinity into a plausible 1: a time step or a take
  // the model was never meant for (stamps 1e300 s apart) can overflow it.
  if (const std::string bad = first_non_finite_in_frame(estimate, channels_, stream_.frames() - 1); !bad.empty())
    fail("[clean] {}:{}: the cleaned values are not finite: {} (the row's time step is {} s); expected finite "
         "values, the row is not written",
         header_.name, line, bad, dt);
  cleaned_.assign(estimate.begin(), estimate.end());
  if (!raw_) clip_to_weight_range(cleaned_);
  return rewrite_csv_row(header_, text, row_, cleaned_);
}

std::int64_t clean_csv_rows(CsvLineReader& reader, CsvRowCleaner& cleaner,
                            const std::function<void(std::string_view)>& emit) {
  std::string line, out;
  std::int64_t rows = 0;
  while (reader.next(line)) {
    if (blank_csv_line(line)) continue;
    out = cleaner.clean(line, reader.line());
    out += '\n';
    emit(out);
    ++rows;
  }
  return rows;
}

}  // namespace mograd
