#pragma once
// CSV import and export of blendshape sequences: the Live Link Face / ARKit layout
// (/work/shared/formats/LIVELINKFACE.md) and a plain layout (a time column in seconds, then
// one column per channel).
//
// Live Link Face:  Timecode,BlendshapeCount,EyeBlinkLeft,...,RightEyeRoll
//   Timecode "HH:MM:SS:FF.fff", FF.fff the frame number at the capture rate:
//   seconds = HH*3600 + MM*60 + SS + FF.fff / rate. The rate is not in the file: it is told
//   from the largest frame number seen (rate = max floor(FF) + 1, rounded up to a common
//   rate when within 10%), or 60 (the iPhone default) when the take never rolls over a
//   second; CsvImportOptions::fps overrides. Timecodes wrap at midnight. BlendshapeCount
//   must equal the number of columns that follow it.
// Plain:  time,JawOpen,EyeBlinkLeft,...   (time in seconds; fps estimated from the steps)
//
// Column names are matched to the caller's channel list case-insensitively. Unknown columns
// are skipped and listed; channels the file lacks are filled with 0 and listed. Every
// malformed input raises mograd::Error naming the file, the line, the column and what was
// expected.
// The reader is built from the line-at-a-time pieces of csv_rows.h, which a stream of rows
// (mograd clean --stream) uses too.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "train/data/sequence.h"

namespace mograd {

enum class CsvLayout { automatic, live_link_face, plain };

// The 61 value columns of a Live Link Face CSV, in its order (52 ARKit blendshapes, then
// head and eye rotations in radians).
const std::vector<std::string>& live_link_face_columns();

struct CsvImportOptions {
  // automatic: Live Link Face when a column is named "Timecode", plain otherwise.
  CsvLayout layout = CsvLayout::automatic;
  // Live Link Face: the capture rate of the frame numbers (0: infer it, see above).
  // Plain: the nominal fps stored in the sequence (0: estimated from the median step).
  double fps = 0.0;
  // Plain: the time column's name (case-insensitive). Empty: the first column named
  // time, time_s, seconds, t or timestamp.
  std::string time_column;
  // Live Link Face: shift time so that the first frame is at 0 (start_seconds keeps the
  // first timecode). Plain files keep their time values as written.
  bool zero_time = true;
  // Lines longer than this are an error (a binary file, a missing newline).
  std::size_t max_line_bytes = std::size_t{1} << 20;
};

struct CsvImportResult {
  // id = the file's stem; time [T] float64 strictly increasing; clean [T, C] float32 in the
  // order of the channel list; fps set. subject/split/group are left for the caller.
  Sequence sequence;
  CsvLayout layout = CsvLayout::plain;       // the layout found (never automatic)
  std::vector<std::string> unknown_columns;  // header names matching no channel (skipped)
  std::vector<std::string> missing_channels; // channels with no column (filled with 0)
  std::string fps_source;   // "option", "timecode" (frame numbers), "default" (60), "estimated"
  double start_seconds = 0; // Live Link Face: first timecode, seconds since midnight
  std::string start_timecode;  // Live Link Face: the first row's Timecode cell
  std::int64_t gaps = 0;    // steps longer than 1.5 frame periods (dropped frames)
};

// Reads `path`. `channels`: the rig's channel names (non-empty, unique case-insensitively).
// Throws mograd::Error on malformed input, and when no column matches any channel.
CsvImportResult import_csv(const std::string& path, const std::vector<std::string>& channels,
                           const CsvImportOptions& options = {});
// The same on text in memory; `name` stands for the file in messages and gives the id.
CsvImportResult import_csv_text(std::string_view text, const std::string& name,
                                const std::vector<std::string>& channels,
                                const CsvImportOptions& options = {});

struct CsvExportOptions {
  CsvLayout layout = CsvLayout::plain;  // automatic means plain here
  // The value columns of the header, matched to `channels` case-insensitively; columns with
  // no channel are written as 0. Empty: plain writes `channels`; Live Link Face writes the
  // 61 live_link_face_columns() (so that other tools read it).
  std::vector<std::string> columns;
  // Live Link Face: frame rate of the timecodes (0: the sequence's fps; if that is 0 too,
  // estimated from the median step, rounded to an integer).
  double fps = 0.0;
  // Live Link Face: timecode of time 0, in seconds since midnight (e.g. an import's
  // start_seconds). Timecodes wrap at midnight.
  double start_seconds = 0.0;
  bool noisy = false;  // write sequence.noisy instead of sequence.clean
};

struct CsvExportResult {
  std::vector<std::string> unwritten_channels;  // channels with no column in the header
  std::vector<std::string> zero_columns;        // header columns with no channel (all 0)
};

// Writes `sequence` (time [T], clean or noisy [T, C] with C == channels.size()) to `path`
// atomically: a temporary file beside it, flushed, then renamed over `path`.
// Values are written with the shortest text that reads back to the same float (plain time:
// the same double); Live Link Face frame numbers with 3 decimals, as the format has them.
CsvExportResult export_csv(const std::string& path, const Sequence& sequence,
                           const std::vector<std::string>& channels, const CsvExportOptions& options = {});
// The same, returning the text.
std::string format_csv(const Sequence& sequence, const std::vector<std::string>& channels,
                       const CsvExportOptions& options = {}, CsvExportResult* result = nullptr);

}  // namespace mograd
