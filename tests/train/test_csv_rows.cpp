// The line-at-a-time CSV reader (train/data/csv_rows.h): the header's analysis, rows with
// where their cells lie, the clock, rewritten rows that keep every other cell byte for
// byte, and — the point of the pieces — a row-by-row reader that stops on the same first
// error, with the same message, as import_csv does on the whole text.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "train/data/csv_rows.h"

namespace mograd {
namespace {

using test::error_of;

CsvHeader header_of(const std::string& text, const std::vector<std::string>& channels, std::stringbuf& buf,
                    CsvLineReader& reader, const CsvImportOptions& opt = {}) {
  buf.str(text);
  return read_csv_header(reader, channels, opt);
}

TEST(CsvHeader, LiveLinkFaceColumnsMatchChannelsInAnyOrderAndCase) {
  std::stringbuf buf;
  CsvLineReader reader(&buf, "take.csv", 1024);
  const CsvHeader h = header_of("Timecode,BlendShapeCount,JawOpen,HeadYaw,EYEBLINKLEFT\n", {"eyeBlinkLeft", "jawOpen", "mouthClose"},
                                buf, reader);
  EXPECT_EQ(h.name, "take.csv");
  EXPECT_EQ(h.line, 1);
  EXPECT_EQ(h.text, "Timecode,BlendShapeCount,JawOpen,HeadYaw,EYEBLINKLEFT");
  EXPECT_EQ(h.layout, CsvLayout::live_link_face);
  EXPECT_EQ(h.time_column, 0u);
  EXPECT_EQ(h.count_column, 1);
  EXPECT_EQ(h.channel_count, 3u);
  EXPECT_EQ(h.column_channel, (std::vector<std::ptrdiff_t>{-1, -1, 1, -1, 0}));
  EXPECT_EQ(h.unknown_columns, std::vector<std::string>{"HeadYaw"});
  EXPECT_EQ(h.missing_channels, std::vector<std::string>{"mouthClose"});
}

TEST(CsvHeader, DelimiterQuotesBlankLinesAndTimeColumnOption) {
  std::stringbuf buf;
  CsvLineReader reader(&buf, "semi.csv", 1024);
  CsvImportOptions opt;
  opt.time_column = "Sekunden";
  const CsvHeader h = header_of("\xEF\xBB\xBF\n  \n\"Sekunden\";\"jaw;open\";Note\r\n", {"jaw;open"}, buf, reader, opt);
  EXPECT_EQ(h.line, 3);
  EXPECT_EQ(h.delimiter, ';');
  EXPECT_EQ(h.columns, (std::vector<std::string>{"Sekunden", "jaw;open", "Note"}));
  EXPECT_EQ(h.layout, CsvLayout::plain);
  EXPECT_EQ(h.count_column, -1);
  EXPECT_EQ(h.column_channel, (std::vector<std::ptrdiff_t>{-1, 0, -1}));
}

TEST(CsvLineReader, StopsAtTheNewlineSoAPipeIsNotReadAhead) {
  std::stringbuf buf("time,JawOpen\n0,1\n0.1,2");
  CsvLineReader reader(&buf, "stdin", 1024);
  std::string line;
  ASSERT_TRUE(reader.next(line));
  EXPECT_EQ(line, "time,JawOpen");
  EXPECT_EQ(buf.pubseekoff(0, std::ios::cur, std::ios::in), 13);  // just past the first newline
  ASSERT_TRUE(reader.next(line));
  ASSERT_TRUE(reader.next(line));
  EXPECT_EQ(line, "0.1,2");  // a last line without a newline still counts
  EXPECT_EQ(reader.line(), 3);
  EXPECT_FALSE(reader.next(line));
}

TEST(CsvRow, CellsSpansValuesAndRewriteKeepingOtherCellsByteForByte) {
  std::stringbuf buf;
  CsvLineReader reader(&buf, "mem.csv", 1024);
  const CsvHeader h = header_of("time,Note,JawOpen,Other,eyeblinkleft\n", {"EyeBlinkLeft", "JawOpen"}, buf, reader);
  CsvClock clock(h, 0.0);
  CsvRow row;
  const std::string text = R"(0.5 ,"x, ""y"""  , 0.25,  7 ,"1e-1")";
  parse_csv_row(h, text, 2, &clock, row);
  EXPECT_EQ(row.cells, (std::vector<std::string>{"0.5", "x, \"y\"", "0.25", "7", "1e-1"}));
  ASSERT_EQ(row.spans.size(), 5u);
  EXPECT_EQ(text.substr(row.spans[1].first, row.spans[1].second - row.spans[1].first), R"("x, ""y"""  )");
  EXPECT_EQ(row.time.seconds, 0.5);
  EXPECT_EQ(row.values, (std::vector<float>{0.1f, 0.25f}));

  const std::vector<float> cleaned{1.0f / 3.0f, 0.5f};
  const std::string out = rewrite_csv_row(h, text, row, cleaned);
  EXPECT_EQ(out, R"(0.5 ,"x, ""y"""  ,0.5,  7 ,0.33333334)");
  // The shortest text reads back to the same float.
  EXPECT_EQ(std::strtof("0.33333334", nullptr), 1.0f / 3.0f);
}

TEST(CsvClock, LiveLinkFaceTimecodesAtAGivenRateAcrossMidnight) {
  std::stringbuf buf;
  CsvLineReader reader(&buf, "stdin", 1024);
  const CsvHeader h = header_of("Timecode,BlendshapeCount,JawOpen\n", {"JawOpen"}, buf, reader);
  CsvClock clock(h, 30.0);
  CsvRow row;
  parse_csv_row(h, "23:59:59:29.000,1,0.1", 2, &clock, row);
  EXPECT_DOUBLE_EQ(row.time.seconds, 86399 + 29.0 / 30);
  parse_csv_row(h, "00:00:00:00.500,1,0.2", 3, &clock, row);
  EXPECT_DOUBLE_EQ(row.time.seconds, 86400 + 0.5 / 30);
  EXPECT_NE(error_of([&] { parse_csv_row(h, "00:00:00:45.000,1,0", 4, &clock, row); })
                .find("stdin:4: column 1 (Timecode): frame number 45 in '00:00:00:45.000' is not below the frame rate 30"),
            std::string::npos);
  EXPECT_NE(error_of([&] { CsvClock(h, 0.0); }).find("need a frame rate"), std::string::npos);
}

// Reads `text` row by row, as `mograd clean --stream` does (Live Link Face at 60 fps).
void read_row_by_row(const std::string& text, const std::vector<std::string>& channels) {
  std::stringbuf buf(text);
  CsvLineReader reader(&buf, "mem.csv", std::size_t{1} << 20);
  const CsvHeader h = read_csv_header(reader, channels, {});
  CsvClock clock(h, 60.0);
  CsvRow row;
  std::string line;
  while (reader.next(line))
    if (!blank_csv_line(line)) parse_csv_row(h, line, reader.line(), &clock, row);
}

TEST(CsvRow, RowByRowStopsOnTheSameErrorAsImport) {
  const std::vector<std::string> channels{"JawOpen", "EyeBlinkLeft"};
  const char* bad[] = {
      "",                                                      // empty
      "0,0.1,0.2\n",                                           // numbers for a header
      "time,,JawOpen\n0,1,2\n",                                // unnamed column
      "time,JawOpen,jawopen\n0,1,2\n",                         // repeated column
      "JawOpen,EyeBlinkLeft\n0.1,0.2\n",                       // no time column
      "time,JawOpen,EyeBlinkLeft\n0.0,0.1,0.2\n0.1,0.2\n",     // ragged
      "time,JawOpen,EyeBlinkLeft\n0.0,0.1,0.2\n0.1,0.2,abc\n", // not a number
      "time,JawOpen\n0,\n",                                    // empty cell
      "time,JawOpen\n0,nan\n",
      "time,JawOpen\n0,1e39\n",
      "time,JawOpen\n0,\"0.1\n",                               // unclosed quote
      "time,JawOpen\n0,0\n0.1,0\n0.05,0\n",                    // backwards
      "time,JawOpen\n0,0\n0.1,0\n0.1,0\n",                     // repeated
      "time,JawOpen\n0,0\n0.1,0\n0.05,abc\n",                  // backwards, then a bad cell: time first
      "Timecode,BlendshapeCount,JawOpen\n10:00:00:05.000,1,0.1\n10:00:00:06.000,1,0.2\n10:00:00:04.000,1,0.3\n",
      "Timecode,BlendshapeCount,JawOpen\n10:00:00:05.000,1,0\n10:00:00:05.000,1,0\n",
      "Timecode,BlendshapeCount,JawOpen\n10:00:00:00.000,1,0\n10:00:01,1,0\n",
      "Timecode,BlendshapeCount,JawOpen,EyeBlinkLeft\n10:00:00:00.000,61,0,0\n",
  };
  for (const char* text : bad) {
    const std::string whole = error_of([&] { import_csv_text(text, "mem.csv", channels); });
    EXPECT_NE(whole, "(no error)") << text;
    EXPECT_EQ(error_of([&] { read_row_by_row(text, channels); }), whole) << text;
  }
}

}  // namespace
}  // namespace mograd
