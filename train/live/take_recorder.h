#pragma once
// A Live Link Face CSV written while frames arrive (the app's own layout: Timecode,
// BlendshapeCount, the 61 value columns, so `mograd import` and other tools read it).
// Rows collect in memory and go to the file at least once a second, whole rows in one
// write(2) each time: a crash or a kill loses at most the last second and leaves only
// complete rows (the header is written when the file is made). The file is fsync'ed when
// closed. A write that fails partway (a full disk) is cut back to its last whole row. A value
// that is not finite is refused: no reader takes a CSV holding one. Appending allocates
// nothing once the buffer has grown to a second of rows.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <sys/types.h>

#include "train/live/live_time.h"
#include "train/live/livelink_packet.h"

namespace mograd {

class TakeRecorder {
 public:
  // Creates `path` (which must not exist) and writes its header.
  explicit TakeRecorder(std::string path);
  ~TakeRecorder();
  TakeRecorder(const TakeRecorder&) = delete;
  TakeRecorder& operator=(const TakeRecorder&) = delete;

  // One row: `t`'s timecode and `values` (packet order) in the CSV's column order; throws
  // naming the frame and channel of a value that is not finite, writing nothing of the row.
  void append(const LiveFrameTime& t, const std::array<float, kLiveLinkValues>& values);
  // Writes the rows held when a second has passed since the last write (`now_ns`:
  // a steady clock), or when `force`.
  void flush(std::int64_t now_ns, bool force = false);
  const std::string& path() const { return path_; }
  std::int64_t rows() const { return rows_; }

 private:
  void write_all();
  std::string path_;
  int fd_ = -1;
  std::string buffer_;
  std::array<std::size_t, kLiveLinkValues> column_of_slot_{};  // CSV value column → packet slot
  std::vector<std::string> names_;                              // packet order
  std::int64_t rows_ = 0, last_flush_ns_ = 0;
  off_t written_ = 0;  // the file's length: whole rows
};

}  // namespace mograd
