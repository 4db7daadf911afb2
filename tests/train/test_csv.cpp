// CSV import/export (train/data/csv.h): the Live Link Face layout of
// /work/shared/formats/LIVELINKFACE.md, the plain layout, every malformed-input error, and
// round trips through export.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

#include "tensor/error.h"
#include "train/data/csv.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

std::string fixture(const std::string& name) {
  return (fs::path(MOGRAD_TEST_DATA) / "csv" / name).string();
}

// The rig's channel list in these tests: the 52 ARKit blendshapes and one the files lack.
std::vector<std::string> rig_channels() {
  std::vector<std::string> c(live_link_face_columns().begin(), live_link_face_columns().begin() + 52);
  c.push_back("ExtraChannel");
  return c;
}

std::size_t index_of(const std::vector<std::string>& v, const std::string& s) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i] == s) return i;
  ADD_FAILURE() << s << " not in list";
  return 0;
}

float value(const Sequence& s, std::int64_t t, std::size_t c) {
  return s.clean.data<float>()[t * s.clean.shape()[1] + static_cast<std::int64_t>(c)];
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Runs `f`, expects a mograd::Error whose message holds every piece of `parts`.
template <class F> void expect_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no error thrown; expected one mentioning " << *parts.begin();
  } catch (const Error& e) {
    std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "message: " << msg << "\nlacks: " << p;
  }
}

void expect_text_error(const std::string& text, std::initializer_list<std::string> parts,
                       const CsvImportOptions& opt = {}) {
  expect_error([&] { import_csv_text(text, "mem.csv", {"JawOpen", "EyeBlinkLeft"}, opt); }, parts);
}

// A temporary directory for export tests, removed afterwards.
struct TempDir {
  fs::path dir;
  TempDir() {
    dir = fs::temp_directory_path() / ("mograd_csv_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string operator/(const std::string& name) const { return (dir / name).string(); }
};

// ---- fixtures -----------------------------------------------------------------------

TEST(CsvImport, LiveLinkFace60fpsTake) {
  const auto channels = rig_channels();
  CsvImportResult r = import_csv(fixture("llf_60fps.csv"), channels);
  const Sequence& s = r.sequence;
  EXPECT_EQ(r.layout, CsvLayout::live_link_face);
  EXPECT_EQ(s.id, "llf_60fps");
  ASSERT_EQ(s.frames(), 9);
  EXPECT_EQ(s.clean.shape()[1], 53);
  EXPECT_EQ(s.time.dtype(), Dtype::f64);
  EXPECT_EQ(s.clean.dtype(), Dtype::f32);
  // Frame numbers run to 59 before the seconds roll over: 60 fps.
  EXPECT_EQ(s.fps, 60.0);
  EXPECT_EQ(r.fps_source, "timecode");
  EXPECT_EQ(r.start_timecode, "10:00:00:55.000");
  EXPECT_NEAR(r.start_seconds, 36000 + 55.0 / 60, 1e-9);
  // seconds = SS + FF.fff / rate, relative to the first frame; the dropped frame leaves a gap.
  const std::vector<double> t = s.time.to_vector();
  const double ff[] = {55.000, 56.001, 57.002, 58.003, 59.004, 60.005, 61.006, 63.008, 64.009};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(t[i], (ff[i] - 55.0) / 60, 1e-9) << i;
  EXPECT_EQ(r.gaps, 1);
  // Values in channel order.
  EXPECT_FLOAT_EQ(value(s, 0, index_of(channels, "JawOpen")), 0.1f);
  EXPECT_FLOAT_EQ(value(s, 8, index_of(channels, "JawOpen")), 0.55f);
  EXPECT_FLOAT_EQ(value(s, 3, index_of(channels, "EyeBlinkLeft")), 0.81f);
  EXPECT_FLOAT_EQ(value(s, 3, index_of(channels, "EyeBlinkRight")), 0.0f);
  // Head/eye rotations are not rig channels: listed and skipped. The extra channel is missing.
  const std::vector<std::string> unknown(live_link_face_columns().begin() + 52, live_link_face_columns().end());
  EXPECT_EQ(r.unknown_columns, unknown);
  EXPECT_EQ(r.missing_channels, std::vector<std::string>{"ExtraChannel"});
  for (int i = 0; i < 9; ++i) EXPECT_EQ(value(s, i, 52), 0.0f);
}

TEST(CsvImport, LiveLinkFaceAcrossMidnightAt30fps) {
  // "BlendShapeCount" spelling, CRLF line ends, timecodes wrapping at midnight.
  CsvImportResult r = import_csv(fixture("llf_midnight_30fps.csv"), rig_channels());
  EXPECT_EQ(r.sequence.fps, 30.0);
  EXPECT_EQ(r.fps_source, "timecode");
  ASSERT_EQ(r.sequence.frames(), 6);
  const std::vector<double> t = r.sequence.time.to_vector();
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(t[i], i / 30.0, 1e-9) << i;
  EXPECT_NEAR(r.start_seconds, 86399 + 27.0 / 30, 1e-9);
  EXPECT_EQ(r.gaps, 0);
  EXPECT_FLOAT_EQ(value(r.sequence, 5, index_of(rig_channels(), "JawOpen")), 0.6f);
  EXPECT_FLOAT_EQ(value(r.sequence, 5, index_of(rig_channels(), "MouthClose")), 0.05f);
}

TEST(CsvImport, LiveLinkFaceAbsoluteTimeAndRateOption) {
  CsvImportOptions opt;
  opt.zero_time = false;
  opt.fps = 120;  // frame numbers below 120 are valid at 120 fps
  CsvImportResult r = import_csv(fixture("llf_60fps.csv"), rig_channels(), opt);
  EXPECT_EQ(r.sequence.fps, 120.0);
  EXPECT_EQ(r.fps_source, "option");
  EXPECT_NEAR(r.sequence.time.to_vector()[0], 36000 + 55.0 / 120, 1e-9);
}

TEST(CsvImport, ShortTakeWithoutRolloverDefaultsTo60) {
  CsvImportResult r = import_csv_text("Timecode,BlendshapeCount,JawOpen\n"
                                      "10:00:00:00.000,1,0.1\n10:00:00:01.000,1,0.2\n10:00:00:02.001,1,0.3\n",
                                      "short.csv", {"JawOpen"});
  EXPECT_EQ(r.sequence.fps, 60.0);
  EXPECT_EQ(r.fps_source, "default");
  EXPECT_NEAR(r.sequence.time.to_vector()[2], 2.001 / 60, 1e-9);
}

TEST(CsvImport, PlainLayoutCaseInsensitive) {
  const auto channels = rig_channels();
  CsvImportResult r = import_csv(fixture("plain.csv"), channels);
  EXPECT_EQ(r.layout, CsvLayout::plain);
  ASSERT_EQ(r.sequence.frames(), 4);
  EXPECT_EQ(r.sequence.fps, 30.0);  // estimated from the median step, snapped
  EXPECT_EQ(r.fps_source, "estimated");
  EXPECT_EQ(r.sequence.time.to_vector(), (std::vector<double>{0, 0.0333333, 0.0666667, 0.1}));
  EXPECT_EQ(r.unknown_columns, std::vector<std::string>{"Subject"});  // text column, skipped unread
  EXPECT_EQ(r.missing_channels.size(), channels.size() - 3);
  EXPECT_FLOAT_EQ(value(r.sequence, 2, index_of(channels, "JawOpen")), 0.3f);
  EXPECT_FLOAT_EQ(value(r.sequence, 2, index_of(channels, "EyeBlinkLeft")), 0.9f);
  EXPECT_FLOAT_EQ(value(r.sequence, 2, index_of(channels, "MouthClose")), 0.05f);
  EXPECT_FLOAT_EQ(value(r.sequence, 2, index_of(channels, "BrowInnerUp")), 0.0f);
}

TEST(CsvImport, PlainLayoutOptionsQuotesAndDelimiters) {
  CsvImportOptions opt;
  opt.time_column = "Sekunden";
  opt.fps = 25;
  CsvImportResult r = import_csv_text("\xEF\xBB\xBF\"Sekunden\";\"jaw;open\";EyeBlinkLeft\n\n0;1;+2\n0.5 ; 3 ; 4e-1\n\n",
                                      "semi.csv", {"jaw;open", "EyeBlinkLeft"}, opt);
  ASSERT_EQ(r.sequence.frames(), 2);
  EXPECT_EQ(r.sequence.fps, 25.0);
  EXPECT_EQ(r.fps_source, "option");
  EXPECT_EQ(r.gaps, 1);
  EXPECT_EQ(r.sequence.clean.to_vector(), (std::vector<double>{1, 2, 3, 0.4f}));
  EXPECT_TRUE(r.missing_channels.empty());
  EXPECT_TRUE(r.unknown_columns.empty());
}

// ---- errors -------------------------------------------------------------------------

TEST(CsvErrors, EmptyFileAndHeaderOnly) {
  expect_error([] { import_csv(fixture("empty.csv"), {"JawOpen"}); }, {"empty.csv", "empty", "header"});
  expect_text_error("\n  \n", {"mem.csv", "empty"});
  expect_error([] { import_csv(fixture("header_only.csv"), {"JawOpen"}); }, {"header_only.csv", "no data rows"});
}

TEST(CsvErrors, MissingFile) {
  expect_error([] { import_csv(fixture("does_not_exist.csv"), {"JawOpen"}); }, {"does_not_exist.csv", "cannot open"});
  expect_error([] { import_csv(fixture(""), {"JawOpen"}); }, {"directory"});
}

TEST(CsvErrors, MissingHeader) {
  expect_text_error("0,0.1,0.2\n1,0.2,0.3\n", {"mem.csv:1", "expected a header row"});
  expect_text_error("time,,JawOpen\n0,1,2\n", {"mem.csv:1", "column 2 has no name"});
  expect_text_error("time,JawOpen,jawopen\n0,1,2\n", {"mem.csv:1", "columns 2 (JawOpen) and 3 (jawopen)"});
}

TEST(CsvErrors, MissingTimeColumn) {
  expect_text_error("JawOpen,EyeBlinkLeft\n0.1,0.2\n", {"mem.csv:1", "no time column", "time"});
  CsvImportOptions opt;
  opt.time_column = "stamp";
  expect_text_error("time,JawOpen\n0,0.1\n", {"mem.csv:1", "no time column", "'stamp'"}, opt);
  opt = {};
  opt.layout = CsvLayout::live_link_face;
  expect_text_error("time,JawOpen\n0,0.1\n", {"mem.csv:1", "Timecode"}, opt);
}

TEST(CsvErrors, RaggedRows) {
  expect_error([] { import_csv(fixture("ragged.csv"), {"JawOpen", "EyeBlinkLeft"}); },
               {"ragged.csv:3", "expected 3 cells", "found 2"});
  expect_text_error("time,JawOpen\n0,0.1,0.5\n", {"mem.csv:2", "expected 2 cells", "found 3"});
}

TEST(CsvErrors, NonNumericCells) {
  expect_error([] { import_csv(fixture("nonnumeric.csv"), {"JawOpen", "EyeBlinkLeft"}); },
               {"nonnumeric.csv:3", "column 3 (EyeBlinkLeft)", "expected a number", "'abc'"});
  expect_text_error("time,JawOpen\n0,\n", {"mem.csv:2", "column 2 (JawOpen)", "empty cell"});
  expect_text_error("time,JawOpen\n0,0.1x\n", {"mem.csv:2", "column 2", "'0.1x'"});
  expect_text_error("time,JawOpen\nzero,0.1\n", {"mem.csv:2", "column 1 (time)", "'zero'"});
  expect_text_error("time,JawOpen\n0,\"0.1\n", {"mem.csv:2", "closing quote"});
}

TEST(CsvErrors, NanAndInf) {
  expect_error([] { import_csv(fixture("nan.csv"), {"JawOpen"}); }, {"nan.csv:3", "column 2 (JawOpen)", "NaN"});
  expect_text_error("time,JawOpen\n0,inf\n", {"mem.csv:2", "column 2", "finite"});
  expect_text_error("time,JawOpen\n0,-Infinity\n", {"mem.csv:2", "finite"});
  expect_text_error("time,JawOpen\n0,1e400\n", {"mem.csv:2", "finite"});
  expect_text_error("time,JawOpen\n0,1e39\n", {"mem.csv:2", "float32 range"});
  expect_text_error("time,JawOpen\nnan,0\n", {"mem.csv:2", "column 1 (time)", "NaN"});
}

TEST(CsvErrors, TimeGoingBackwardsOrRepeated) {
  expect_text_error("time,JawOpen\n0,0\n0.1,0\n0.05,0\n", {"mem.csv:4", "column 1 (time)", "backwards", "line 3"});
  expect_text_error("time,JawOpen\n0,0\n0.1,0\n0.1,0\n", {"mem.csv:4", "repeats", "line 3"});
  expect_error([] { import_csv(fixture("backwards_timecode.csv"), {"JawOpen"}); },
               {"backwards_timecode.csv:4", "column 1 (Timecode)", "backwards", "10:00:00:06.000"});
  expect_text_error("Timecode,BlendshapeCount,JawOpen\n10:00:00:05.000,1,0\n10:00:00:05.000,1,0\n",
                    {"mem.csv:3", "repeats", "line 2"});
}

TEST(CsvErrors, BadTimecodes) {
  const std::string head = "Timecode,BlendshapeCount,JawOpen\n10:00:00:00.000,1,0\n";
  for (const char* bad : {"10:00:01", "10-00-01-00", "1a:00:01:00.0", "10:00:01:00.0.1", "25:00:00:00", "10:61:00:00",
                          "10:00:00:x", ""})
    expect_text_error(head + bad + ",1,0\n", {"mem.csv:3", "column 1 (Timecode)", "HH:MM:SS:FF.fff"});
  CsvImportOptions opt;
  opt.fps = 30;
  expect_text_error(head + "10:00:00:45.000,1,0\n", {"mem.csv:3", "not below the frame rate 30"}, opt);
}

TEST(CsvErrors, BlendshapeCountMustCountTheColumnsAfterIt) {
  expect_text_error("Timecode,BlendshapeCount,JawOpen,EyeBlinkLeft\n10:00:00:00.000,61,0,0\n",
                    {"mem.csv:2", "column 2 (BlendshapeCount)", "expected 2", "'61'"});
  expect_text_error("Timecode,BlendshapeCount,JawOpen\n10:00:00:00.000,one,0\n", {"mem.csv:2", "column 2", "'one'"});
}

TEST(CsvErrors, HugeLinesAndBinaryInput) {
  std::string huge = "time,JawOpen\n0," + std::string(3 << 20, '1') + "\n";
  expect_text_error(huge, {"mem.csv:2", "longer than"});
  CsvImportOptions opt;
  opt.max_line_bytes = 64;
  expect_text_error("time,JawOpen\n" + std::string(100, ' ') + "0,1\n", {"mem.csv:2", "longer than 64"}, opt);
  expect_text_error(std::string("time,JawOpen\n0,\0\x01\n", 18), {"mem.csv:2", "NUL"});
  // Random bytes never crash: they give an Error.
  std::string junk;
  for (int i = 0; i < 5000; ++i) junk.push_back(static_cast<char>((i * 7919 + 13) % 251 + 1));
  EXPECT_THROW(import_csv_text(junk, "junk.csv", {"JawOpen"}), Error);
}

TEST(CsvErrors, MutatedFilesGiveErrorsNotCrashes) {
  // Every byte-level damage of the fixtures either still imports (with valid output) or
  // raises mograd::Error; anything else (a crash, another exception) fails the test.
  const auto channels = rig_channels();
  const char* pieces[] = {",", "\n", ":", ".", "\"", "nan", "-", "99:99:99:99", "1e999", "", "\r\n", ";"};
  for (const char* name : {"llf_60fps.csv", "plain.csv", "llf_midnight_30fps.csv"}) {
    const std::string text = read_text(fixture(name));
    std::uint64_t state = 12345;
    for (int trial = 0; trial < 400; ++trial) {
      std::string m = text;
      for (int k = 0; k < 1 + trial % 3; ++k) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        const std::size_t at = (state >> 33) % m.size();
        const std::size_t len = (state >> 20) % 4;
        m.replace(at, std::min(len, m.size() - at), pieces[(state >> 10) % std::size(pieces)]);
      }
      try {
        CsvImportResult r = import_csv_text(m, name, channels);
        const auto t = r.sequence.time.to_vector();
        for (std::size_t i = 1; i < t.size(); ++i) ASSERT_GT(t[i], t[i - 1]);
        for (double v : r.sequence.clean.to_vector()) ASSERT_TRUE(std::isfinite(v));
      } catch (const Error&) {
      }
    }
  }
}

TEST(CsvErrors, ChannelLists) {
  expect_error([] { import_csv_text("time,Foo,Bar\n0,1,2\n", "mem.csv", {"JawOpen"}); },
               {"mem.csv:1", "none of the columns", "Foo, Bar"});
  expect_error([] { import_csv_text("time,JawOpen\n0,1\n", "mem.csv", {}); }, {"channel list is empty"});
  expect_error([] { import_csv_text("time,JawOpen\n0,1\n", "mem.csv", {"JawOpen", "jawOpen"}); }, {"differ only in case"});
}

// ---- export ------------------------------------------------------------------------

Sequence make_sequence(std::int64_t T, std::int64_t C, double fps, double jitter) {
  Sequence s;
  s.id = "take";
  s.fps = fps;
  std::vector<double> t(T), v(T * C);
  for (std::int64_t i = 0; i < T; ++i) t[i] = i / fps + (i % 3 == 1 ? jitter : 0.0);
  for (std::int64_t i = 0; i < T * C; ++i) v[i] = std::sin(0.37 * i) * 0.5 + 0.5 + (i % 5 == 0 ? 1e-7 : 0);
  s.time = Tensor::from(std::span<const double>(t), {T}, Dtype::f64);
  s.clean = Tensor::from(std::span<const double>(v), {T, C}, Dtype::f32);
  return s;
}

TEST(CsvExport, PlainRoundTripIsExact) {
  TempDir tmp;
  const auto channels = rig_channels();
  Sequence x = make_sequence(75, static_cast<std::int64_t>(channels.size()), 60, 0.0012345678901);
  const std::string path = tmp / "plain_out.csv";
  CsvExportResult w = export_csv(path, x, channels);
  EXPECT_TRUE(w.unwritten_channels.empty());
  EXPECT_TRUE(w.zero_columns.empty());
  CsvImportResult r = import_csv(path, channels);
  EXPECT_EQ(r.layout, CsvLayout::plain);
  EXPECT_TRUE(r.missing_channels.empty());
  EXPECT_TRUE(r.unknown_columns.empty());
  EXPECT_EQ(r.sequence.time.to_vector(), x.time.to_vector());
  EXPECT_EQ(r.sequence.clean.to_vector(), x.clean.to_vector());
  EXPECT_EQ(r.sequence.fps, 60.0);
  EXPECT_EQ(r.sequence.id, "plain_out");
}

TEST(CsvExport, LiveLinkFaceRoundTrip) {
  TempDir tmp;
  const auto& cols = live_link_face_columns();
  Sequence x = make_sequence(150, static_cast<std::int64_t>(cols.size()), 60, 0.25 / 60);  // quarter-frame jitter
  CsvExportOptions opt;
  opt.layout = CsvLayout::live_link_face;
  opt.start_seconds = 11 * 3600 + 25 * 60 + 20 + 22.44 / 60;
  const std::string path = tmp / "llf_out.csv";
  export_csv(path, x, cols, opt);
  const std::string text = read_text(path);
  EXPECT_EQ(text.substr(0, text.find('\n')).find("Timecode,BlendshapeCount,EyeBlinkLeft,"), 0u);
  EXPECT_NE(text.find("\n11:25:20:22.440,61,"), std::string::npos);
  CsvImportResult r = import_csv(path, cols);
  EXPECT_EQ(r.layout, CsvLayout::live_link_face);
  EXPECT_EQ(r.sequence.fps, 60.0);
  EXPECT_EQ(r.fps_source, "timecode");
  EXPECT_NEAR(r.start_seconds, opt.start_seconds, 1e-6);
  EXPECT_EQ(r.sequence.clean.to_vector(), x.clean.to_vector());
  const auto t0 = x.time.to_vector(), t1 = r.sequence.time.to_vector();
  ASSERT_EQ(t0.size(), t1.size());
  for (std::size_t i = 0; i < t0.size(); ++i) EXPECT_NEAR(t1[i], t0[i], 0.5e-3 / 60 + 1e-9) << i;
}

TEST(CsvExport, LiveLinkFaceAcrossMidnightAndDefaultColumns) {
  // A rig with fewer channels: the 61 standard columns are written, the absent ones as 0.
  const std::vector<std::string> channels = {"jawOpen", "EyeBlinkLeft", "Custom"};
  Sequence x = make_sequence(40, 3, 30, 0);
  CsvExportOptions opt;
  opt.layout = CsvLayout::live_link_face;
  opt.start_seconds = 86399.5;
  CsvExportResult w;
  const std::string text = format_csv(x, channels, opt, &w);
  EXPECT_EQ(w.unwritten_channels, std::vector<std::string>{"Custom"});
  EXPECT_EQ(w.zero_columns.size(), 59u);
  EXPECT_NE(text.find("\n23:59:59:15.000,61,"), std::string::npos);
  EXPECT_NE(text.find("\n00:00:00:00.000,61,"), std::string::npos);
  CsvImportResult r = import_csv_text(text, "wrapped.csv", channels);
  EXPECT_EQ(r.sequence.fps, 30.0);
  EXPECT_EQ(r.missing_channels, std::vector<std::string>{"Custom"});
  const auto t0 = x.time.to_vector(), t1 = r.sequence.time.to_vector();
  for (std::size_t i = 0; i < t0.size(); ++i) EXPECT_NEAR(t1[i], t0[i], 1e-9) << i;
  for (std::int64_t i = 0; i < 40; ++i) {
    EXPECT_EQ(value(r.sequence, i, 0), value(x, i, 0));
    EXPECT_EQ(value(r.sequence, i, 2), 0.0f);
  }
}

TEST(CsvExport, ReexportedFixtureKeepsItsTimecodes) {
  const auto& cols = live_link_face_columns();
  CsvImportResult r = import_csv(fixture("llf_60fps.csv"), cols);
  CsvExportOptions opt;
  opt.layout = CsvLayout::live_link_face;
  opt.start_seconds = r.start_seconds;
  std::istringstream a(read_text(fixture("llf_60fps.csv"))), b(format_csv(r.sequence, cols, opt));
  std::string la, lb;
  int lines = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    EXPECT_EQ(la.substr(0, la.find(',')), lb.substr(0, lb.find(','))) << "line " << lines + 1;
    ++lines;
  }
  EXPECT_EQ(lines, 10);
  CsvImportResult again = import_csv_text(format_csv(r.sequence, cols, opt), "again.csv", cols);
  EXPECT_EQ(again.sequence.clean.to_vector(), r.sequence.clean.to_vector());
}

TEST(CsvExport, QuotedNamesAndNoisy) {
  const std::vector<std::string> channels = {"a,b", "say \"hi\"", " pad"};
  Sequence x = make_sequence(5, 3, 10, 0);
  x.noisy = make_sequence(5, 3, 10, 0).clean;
  x.noisy.data<float>()[0] = 0.125f;
  CsvExportOptions opt;
  opt.noisy = true;
  const std::string text = format_csv(x, channels, opt);
  EXPECT_EQ(text.substr(0, text.find('\n')), "time,\"a,b\",\"say \"\"hi\"\"\",\" pad\"");
  CsvImportResult r = import_csv_text(text, "q.csv", channels);
  EXPECT_TRUE(r.missing_channels.empty());
  EXPECT_EQ(r.sequence.clean.to_vector(), x.noisy.to_vector());
}

TEST(CsvExport, AtomicOverwrite) {
  TempDir tmp;
  const std::string path = tmp / "out.csv";
  { std::ofstream(path) << "old contents\n"; }
  Sequence x = make_sequence(4, 1, 30, 0);
  export_csv(path, x, {"JawOpen"});
  EXPECT_EQ(read_text(path).substr(0, 13), "time,JawOpen\n");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.dir)) ++files;
  EXPECT_EQ(files, 1u);  // no temporary left behind
  // A failed export leaves the old file alone.
  Sequence bad = x;
  bad.clean = x.clean.clone();
  bad.clean.data<float>()[2] = std::nanf("");
  expect_error([&] { export_csv(path, bad, {"JawOpen"}); }, {"frame 2", "JawOpen"});
  EXPECT_EQ(read_text(path).substr(0, 13), "time,JawOpen\n");
  expect_error([&] { export_csv((tmp.dir / "no_such_dir" / "x.csv").string(), x, {"JawOpen"}); }, {"no_such_dir", "does not exist"});
}

TEST(CsvExport, Errors) {
  Sequence x = make_sequence(4, 2, 30, 0);
  expect_error([&] { format_csv(x, {"JawOpen"}); }, {"2 channels", "1"});
  Sequence back = x;
  back.time = Tensor::from({0.0, 0.1, 0.1, 0.2}, {4}, Dtype::f64);
  expect_error([&] { format_csv(back, {"A", "B"}); }, {"strictly increasing", "frame 2"});
  expect_error([&] { format_csv(Sequence{}, {"A"}); }, {"no clean data"});
  CsvExportOptions opt;
  opt.noisy = true;
  expect_error([&] { format_csv(x, {"A", "B"}, opt); }, {"no noisy data"});
  // Two stamps closer than the timecode's 1/1000 frame cannot be told apart in Live Link Face.
  Sequence close = x;
  close.time = Tensor::from({0.0, 1e-7, 0.1, 0.2}, {4}, Dtype::f64);
  opt = {};
  opt.layout = CsvLayout::live_link_face;
  expect_error([&] { format_csv(close, {"A", "B"}, opt); }, {"same timecode"});
  Sequence one = make_sequence(1, 2, 30, 0);
  one.fps = 0;
  expect_error([&] { format_csv(one, {"A", "B"}, opt); }, {"frame rate"});
}

}  // namespace
}  // namespace mograd
