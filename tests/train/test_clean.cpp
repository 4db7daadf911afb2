// `mograd clean`'s library parts: CSV rows cleaned one at a time through CleanerStream give
// Cleaner::clean's numbers for the whole take (irregular Δt, a dropped frame, channels in
// another order, Live Link Face timecodes), pass every other cell through, and stop with a
// clear error after the rows already written; a dataset's sequences are cleaned by name.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tensor/ops_elementwise.h"
#include "tests/support/test_support.h"
#include "train/cli/clean_csv.h"
#include "train/cli/clean_dataset.h"
#include "train/data/csv.h"
#include "train/data/windows.h"
#include "train/models/cleaner.h"

namespace mograd {
namespace {

using test::error_of;

const std::vector<std::string> kChannels{"jawOpen", "eyeBlinkLeft", "mouthClose"};

// A small cleaner with random weights, so that its output is not its input.
struct RandomCleaner {
  Generator gen;
  Cleaner model;
  explicit RandomCleaner(std::uint64_t seed) : gen(seed), model(CleanerConfig{.channels = kChannels, .hidden = 8}, gen) {
    for (auto& [name, p] : model.named_parameters()) {
      Tensor t = p.value();  // shares the parameter's buffer
      float* v = t.data<float>();
      for (std::int64_t i = 0; i < t.numel(); ++i) v[i] = static_cast<float>(gen.uniform(-0.3, 0.3));
    }
    // Derivatives of a few per second, a face's own speeds: the estimate leaves [0, 1] in a take.
    for (auto& [name, b] : model.named_buffers())
      if (name == "output_scale") fill_(b, 4.0);
    model.eval();
  }
};

struct Cleaned {
  std::string text;
  std::int64_t rows = 0;
};

Cleaned clean_text(Cleaner& model, const std::string& csv, double fps, bool raw = false) {
  std::stringbuf buf(csv);
  CsvLineReader reader(&buf, "stdin", 1 << 20);
  CsvRowCleaner cleaner(model, read_csv_header_for(reader, model), fps, WeightFormat::f32, 1, raw);
  Cleaned out{cleaner.header().text + "\n"};
  out.rows = clean_csv_rows(reader, cleaner, [&](std::string_view row) { out.text += row; });
  return out;
}

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

Tensor clipped(Tensor t) {
  clip_to_weight_range({t.data<float>(), static_cast<std::size_t>(t.numel())});
  return t;
}

// The cleaned CSV holds Cleaner::clean's output for the imported take, exactly (clipped to
// [0, 1] unless raw), and the other columns as they were.
void expect_whole_take_result(Cleaner& model, const std::string& input, const Cleaned& out,
                              const CsvImportOptions& opt, const std::vector<std::size_t>& pass_through, bool raw = false) {
  const Sequence noisy = import_csv_text(input, "in.csv", kChannels, opt).sequence;
  const Tensor estimate = model.clean(noisy.clean, frame_deltas(noisy));
  const Tensor expected = raw ? estimate : clipped(estimate.clone());
  const Sequence got = import_csv_text(out.text, "out.csv", kChannels, opt).sequence;
  ASSERT_EQ(got.frames(), noisy.frames());
  EXPECT_EQ(got.clean.to_vector(), expected.to_vector());
  EXPECT_GT(max_abs_diff(expected, noisy.clean), 1e-3);  // the cleaner did change something
  const auto in_lines = lines(input), out_lines = lines(out.text);
  ASSERT_EQ(in_lines.size(), out_lines.size());
  EXPECT_EQ(out_lines[0], in_lines[0]);
  for (std::size_t r = 1; r < in_lines.size(); ++r)
    for (std::size_t c : pass_through) EXPECT_EQ(cells(out_lines[r])[c], cells(in_lines[r])[c]) << r << " " << c;
}

TEST(CleanCsv, PlainRowsEqualCleanerCleanWithIrregularSteps) {
  RandomCleaner r(11);
  Cleaner& model = r.model;
  std::string csv = "time,MouthClose,Note,jawopen,EyeBlinkLeft,HeadYaw\n";
  double t = 0;
  for (int r = 0; r < 40; ++r) {
    t += r == 17 ? 2.0 / 30 : 1.0 / 30 + 0.002 * ((r * 7) % 3);  // jitter and a dropped frame
    csv += fmt::format("{},{},take{},{},{},{}\n", t, 0.2 + 0.1 * std::sin(r), r % 3, 0.5 + 0.4 * std::sin(0.3 * r),
                       r % 9 < 2 ? 0.7 : 0.05, 0.01 * r);
  }
  const Cleaned out = clean_text(model, csv, 60);
  EXPECT_EQ(out.rows, 40);
  expect_whole_take_result(model, csv, out, {}, {0, 2, 5});
  // This random model's estimate leaves [0, 1]: --raw writes it as it is.
  const Cleaned raw = clean_text(model, csv, 60, true);
  EXPECT_NE(raw.text, out.text);
  expect_whole_take_result(model, csv, raw, {}, {0, 2, 5}, true);
}

TEST(CleanCsv, LiveLinkFaceRowsEqualCleanerCleanAtTheGivenRate) {
  RandomCleaner r(12);
  Cleaner& model = r.model;
  std::string csv = "Timecode,BlendshapeCount,EyeBlinkLeft,JawOpen,MouthClose,HeadYaw\n";
  for (int r = 0; r < 30; ++r) {
    const int frame = 50 + r + (r > 12);  // across a second, one frame dropped
    csv += fmt::format("10:00:{:02}:{:02}.{:03},4,{},{},0.05,-0.{:04}\n", frame / 60, frame % 60, r, r % 7 < 2 ? 0.8 : 0.1,
                       0.3 + 0.2 * std::cos(0.4 * r), r);
  }
  const Cleaned out = clean_text(model, csv, 60);
  CsvImportOptions opt;
  opt.fps = 60;
  opt.zero_time = false;  // the stream's seconds, so that Δt is the same to the last bit
  expect_whole_take_result(model, csv, out, opt, {0, 1, 5});
}

TEST(CleanCsv, MissingChannelsAndBadRowsAreClearErrors) {
  RandomCleaner r(13);
  Cleaner& model = r.model;
  EXPECT_NE(error_of([&] { clean_text(model, "time,JawOpen,Foo\n0,1,2\n", 60); })
                .find("stdin:1: the model needs 2 channels that no column holds: eyeBlinkLeft, mouthClose"),
            std::string::npos);
  // The rows before the bad one are out when the error comes.
  std::stringbuf buf("time,JawOpen,EyeBlinkLeft,MouthClose\n0,0.1,0.2,0.3\n0.1,0.1,0.2,0.3\n0.05,0.1,0.2,0.3\n");
  CsvLineReader reader(&buf, "stdin", 1 << 20);
  CsvRowCleaner cleaner(model, read_csv_header_for(reader, model), 60);
  int emitted = 0;
  const std::string err = error_of([&] { clean_csv_rows(reader, cleaner, [&](std::string_view) { ++emitted; }); });
  EXPECT_EQ(emitted, 2);
  EXPECT_NE(err.find("stdin:4: column 1 (time): time 0.05 goes backwards"), std::string::npos) << err;
}

TEST(CleanDataset, TracksCleanedByChannelNameOtherChannelsKept) {
  RandomCleaner r(14);
  Cleaner& model = r.model;
  Dataset ds;
  ds.channels = {"browInnerUp", "MOUTHCLOSE", "jawOpen", "eyeblinkleft"};
  const std::vector<std::int64_t> model_columns{2, 3, 1};  // kChannels in the dataset
  for (int k = 0; k < 2; ++k) {
    Sequence s;
    s.id = fmt::format("s{}", k);
    s.fps = 30;
    s.time = Tensor::from(std::vector<double>{0, 0.03, 0.07, 0.1, 0.2, 0.23}, {6}, Dtype::f64);
    s.clean = test::random_tensor({6, 4}, 20 + k, 0.0, 1.0, Dtype::f32);
    if (k == 0) s.noisy = test::random_tensor({6, 4}, 30, 0.0, 1.0, Dtype::f32);
    ds.sequences.push_back(s);
  }
  const Dataset before = ds;
  clean_dataset(model, ds, "in.h5");
  for (int k = 0; k < 2; ++k) {
    const Sequence& was = before.sequences[k];
    const Sequence& now = ds.sequences[k];
    const Tensor input = k == 0 ? was.noisy : was.clean;  // noisy when there is one
    EXPECT_EQ(now.noisy.to_vector(), input.to_vector());
    Tensor x = Tensor::empty({6, 3});
    for (int t = 0; t < 6; ++t)
      for (int m = 0; m < 3; ++m) x.data<float>()[t * 3 + m] = input.data<float>()[t * 4 + model_columns[m]];
    const Tensor expected = clipped(model.clean(x, frame_deltas(was)));
    for (int t = 0; t < 6; ++t) {
      EXPECT_EQ(now.clean.data<float>()[t * 4], input.data<float>()[t * 4]);  // browInnerUp, not the model's
      for (int m = 0; m < 3; ++m)
        EXPECT_EQ(now.clean.data<float>()[t * 4 + model_columns[m]], expected.data<float>()[t * 3 + m]) << t << m;
    }
  }
  ds.channels = {"jawOpen", "browInnerUp", "eyeBlinkLeft", "x"};
  EXPECT_NE(error_of([&] { clean_dataset(model, ds, "in.h5"); })
                .find("in.h5: the model needs 1 channel that the dataset lacks: mouthClose"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
