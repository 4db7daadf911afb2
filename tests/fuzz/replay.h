#pragma once
// What each fuzz target does with one input, shared by the targets (tests/fuzz/fuzz_*.cpp)
// and the regression tests of the ordinary suite (tests/train/test_fuzz_regressions.cpp),
// which replay every input the fuzzers ever found a bug with. Each returns "" when the input
// was accepted and the mograd::Error's message when it was rejected: both are fine; a crash,
// a sanitizer report, a huge allocation or any other exception is the bug.
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "optim/adam.h"
#include "tensor/error.h"
#include "train/data/csv.h"
#include "train/data/csv_rows.h"
#include "train/data/dataset_io.h"
#include "train/io/checkpoint.h"
#include "train/models/cleaner.h"
#include "train/models/cleaner_training.h"
#include "train/models/gbt_file.h"

namespace mograd::fuzz {

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// read_dataset, and what was read passes the writer's checks too.
inline std::string replay_dataset(const std::string& path) {
  return error_of([&] {
    const Dataset d = read_dataset(path);
    validate_dataset(d, path);
  });
}

// The checkpoint loader, and what resuming a cleaner does with the file
// (train/models/cleaner_training.cpp): a cleaner built from the config, its weights loaded,
// an Adam optimizer's state loaded, the generator's state set.
inline std::string replay_checkpoint(const std::string& path) {
  return error_of([&] {
    const Checkpoint c = load_checkpoint(path);
    if (c.model != "cleaner") return;
    Generator gen(1);
    std::shared_ptr<Cleaner> model = load_cleaner(path, gen);
    Adam adam(model->named_parameters());
    adam.load_state_dict(c.optimizer);
    if (c.rng) gen.set_state(*c.rng);
  });
}

inline const std::vector<std::string>& csv_channels() {
  static const std::vector<std::string> c = {"jawOpen", "eyeBlinkLeft", "eyeBlinkRight", "mouthClose", "browInnerUp",
                                             "HeadYaw"};
  return c;
}

// CSV text read both ways mograd reads CSV: a whole file (import_csv_text, then exported
// again in both layouts) and a live stream one row at a time (csv_rows.h, as
// `mograd clean --stream` does: header, clock, rows, each row rewritten). The input is the
// file byte for byte, except that a first byte below '\t' (no CSV starts so) chooses the
// import options (layout, frame rate, zero_time, the time column) and is not part of the text.
// Returns the errors of both ways, "import: ...; stream: ...".
inline std::string replay_csv(std::string_view text) {
  CsvImportOptions options;
  options.max_line_bytes = 4096;  // the limit's own check, reachable by short inputs
  if (!text.empty() && static_cast<unsigned char>(text[0]) < '\t') {
    const unsigned b = static_cast<unsigned char>(text[0]);
    options.layout = static_cast<CsvLayout>(b % 3);
    options.fps = (b & 3) == 3 ? 29.97 : (b & 4 ? 30.0 : 0.0);
    options.zero_time = (b & 1) == 0;
    if (b == 8) options.time_column = "jawopen";
    text.remove_prefix(1);
  }
  const std::string imported = error_of([&] {
    const CsvImportResult r = import_csv_text(text, "fuzz.csv", csv_channels(), options);
    for (CsvLayout layout : {CsvLayout::plain, CsvLayout::live_link_face}) {
      CsvExportOptions out;
      out.layout = layout;
      out.start_seconds = r.start_seconds;
      (void)format_csv(r.sequence, csv_channels(), out);
    }
  });
  const std::string streamed = error_of([&] {
    std::stringbuf buf{std::string(text), std::ios::in};
    CsvLineReader reader(&buf, "fuzz.csv", options.max_line_bytes);
    const CsvHeader header = read_csv_header(reader, csv_channels(), options);
    CsvClock clock(header, options.fps > 0 ? options.fps : 60.0);
    CsvRow row;
    std::string line;
    const std::vector<float> values(csv_channels().size(), 0.25f);
    while (reader.next(line)) {
      if (blank_csv_line(line)) continue;
      parse_csv_row(header, line, reader.line(), &clock, row);
      (void)rewrite_csv_row(header, line, row, values);
    }
  });
  if (imported.empty() && streamed.empty()) return "";
  return "import: " + imported + "; stream: " + streamed;
}

// The GBT baseline file's checks (train/models/gbt_file.h) on raw text, as `eval cleaner`
// reads <model>.gbt.json, for GbtBaseline's 13 features (gbt.h's kGbtFeatures). Text the
// checks accept must be safe for XGBoost to load and predict with: fuzz_gbt.cpp does that.
inline std::string replay_gbt(std::string_view text) {
  return error_of([&] { check_gbt_model_json("fuzz.gbt.json", text, 13); });
}

}  // namespace mograd::fuzz
