#pragma once
// The CSV reader in pieces that work one line at a time, so that a whole file (import_csv)
// and a live stream (`mograd clean --stream`) read the same layouts with the same checks and
// the same messages: lines, the header's analysis, one data row, the clock that turns time
// cells into strictly increasing seconds, and a row rewritten with new channel values.
//
// Every error is a mograd::Error "[csv] <name>:<line>: column <n> (<header name>): <what>".
#include <cstddef>
#include <cstdint>
#include <span>
#include <streambuf>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "train/data/csv.h"

namespace mograd {

// Lines of at most `max` bytes from a stream buffer, counted from 1, without "\r" and the
// UTF-8 BOM. It reads up to the newline and no further, so on a pipe a line is returned as
// soon as it is complete.
class CsvLineReader {
 public:
  CsvLineReader(std::streambuf* buf, std::string name, std::size_t max);
  bool next(std::string& out);  // false at the end of the input
  std::int64_t line() const { return line_; }
  const std::string& name() const { return name_; }

 private:
  std::streambuf* buf_;
  std::string name_;
  std::size_t max_;
  std::int64_t line_ = 0;
};

// Only spaces and tabs (such lines are skipped, as if absent).
bool blank_csv_line(std::string_view line);

// The header row, analysed against a channel list.
struct CsvHeader {
  std::string name;      // the input in messages (a path, or "stdin")
  std::int64_t line = 0; // where the header is
  std::string text;      // the line as read (no "\r", no BOM)
  char delimiter = ',';  // the most frequent of , ; and tab in the header
  std::vector<std::string> columns;  // the names, unquoted
  CsvLayout layout = CsvLayout::plain;  // never automatic
  std::size_t time_column = 0;         // plain: seconds; Live Link Face: Timecode
  std::ptrdiff_t count_column = -1;    // Live Link Face BlendshapeCount, or -1
  std::size_t channel_count = 0;               // the length of the channel list
  std::vector<std::ptrdiff_t> column_channel;  // per column: its channel's index, or -1
  std::vector<std::string> unknown_columns;    // neither time, count nor a channel
  std::vector<std::string> missing_channels;   // channels no column holds
};

// Reads the first non-blank line of `reader` as the header and matches its names to
// `channels` case-insensitively (CsvImportOptions::layout and time_column apply). Throws
// on a bad channel list, an empty input, numbers where names belong, unnamed or repeated
// columns and a missing time column.
CsvHeader read_csv_header(CsvLineReader& reader, const std::vector<std::string>& channels,
                          const CsvImportOptions& options);

// "HH:MM:SS:FF.fff" split: the seconds of the day and the frame number (at a rate the
// cell does not give).
struct CsvTimecode {
  int seconds_of_day = 0;
  double frame = 0;
};

// One row's time cell, as the clock needs it.
struct CsvRowTime {
  std::int64_t line = 0;
  double seconds = 0;     // plain: the cell's value
  CsvTimecode timecode;   // Live Link Face
  std::string text;       // the cell, for messages
};

// One data row: its cells, where they lie in the line, its time and its channel values.
struct CsvRow {
  std::vector<std::string> cells;  // unquoted and trimmed
  // [begin, end) of each cell in the line, quotes and surrounding blanks included: what a
  // rewritten row replaces.
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  CsvRowTime time;
  std::vector<float> values;  // [channels] in channel order, 0 where no column holds one
};

// Turns rows' time cells into seconds and checks that they strictly increase. Plain: the
// cell's seconds. Live Link Face: HH·3600 + MM·60 + SS + FF.fff / rate, a day added each
// time the timecode wraps at midnight.
class CsvClock {
 public:
  CsvClock(const CsvHeader& header, double rate);  // rate: Live Link Face only (> 0)
  // Live Link Face: throws unless the frame number is below the rate.
  void check_frame(const CsvRowTime& t) const;
  // The row's seconds; throws when they do not come after the previous row's.
  double advance(const CsvRowTime& t);

 private:
  bool timecodes_;
  std::string name_, column_;  // for messages (copies: the clock may outlive the header)
  std::size_t column_index_;
  double rate_;
  double day_ = 0;
  bool started_ = false;
  CsvRowTime previous_;
};

// Parses data line `text` (line number `line`) into `row` (its buffers reused): the cell
// count, the time cell, BlendshapeCount, and every channel cell (a finite number within
// float32). With a clock, row.time.seconds becomes the clock's seconds, checked before the
// channel cells (so a file's first error is the same whichever way it is read); without
// one, a Live Link Face row keeps only its timecode (for a rate told from the whole file).
void parse_csv_row(const CsvHeader& header, std::string_view text, std::int64_t line, CsvClock* clock,
                   CsvRow& row);

// `text` with every channel column's cell replaced by values[column_channel] written with
// the shortest text that reads back to the same float; every other cell unchanged, byte
// for byte. `row` is `text` parsed.
std::string rewrite_csv_row(const CsvHeader& header, std::string_view text, const CsvRow& row,
                            std::span<const float> values);

// ---- small text helpers the reader and the writer share ----------------------------

std::string csv_lower(std::string_view s);
std::string csv_shown(std::string_view cell);  // quoted and cut short, for messages
std::string csv_join(const std::vector<std::string>& names, std::size_t limit = 8);
// The lower-case names; throws (naming `what`) when the list is empty, holds an empty
// name, or two names differ only in case.
std::vector<std::string> check_csv_channels(const std::vector<std::string>& channels, const std::string& what);
// The shortest text that reads back to the same value.
void append_shortest(std::string& out, float v);
void append_shortest(std::string& out, double v);

}  // namespace mograd
