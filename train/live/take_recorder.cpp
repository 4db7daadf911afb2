#include "train/live/take_recorder.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "tensor/error.h"
#include "train/data/csv.h"
#include "train/data/csv_rows.h"
#include "train/data/finite_frames.h"

namespace mograd {

namespace {
constexpr std::int64_t kFlushEveryNs = 1'000'000'000;
constexpr std::size_t kFlushBytes = std::size_t{1} << 18;  // a second of rows at 240 fps
}  // namespace

TakeRecorder::TakeRecorder(std::string path)
    : path_(std::move(path)), names_(live_link_packet_names().begin(), live_link_packet_names().end()) {
  // The CSV's columns by name (it orders the jaw and mouth sides unlike the packet).
  const std::vector<std::string>& columns = live_link_face_columns();
  const auto& names = live_link_packet_names();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    std::size_t s = 0;
    while (s < names.size() && csv_lower(names[s]) != csv_lower(columns[c])) ++s;
    if (s == names.size()) fail("[live] the CSV column {} has no packet value", columns[c]);
    column_of_slot_[c] = s;
  }
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) fail("[live] {}: cannot create the recording: {}", path_, std::strerror(errno));
  buffer_.reserve(kFlushBytes + 4096);
  buffer_ = "Timecode,BlendshapeCount";
  for (const std::string& c : columns) buffer_ += "," + c;
  buffer_ += '\n';
  write_all();
}

TakeRecorder::~TakeRecorder() {
  try {
    write_all();
  } catch (const Error&) {
    // The session's summary has reported the failed write already.
  }
  ::fsync(fd_);
  ::close(fd_);
}

void TakeRecorder::append(const LiveFrameTime& t, const std::array<float, kLiveLinkValues>& values) {
  if (const std::string bad = first_non_finite_in_frame(values, names_, rows_); !bad.empty())
    fail("[live] {}: refusing to record {}", path_, bad);
  append_timecode(buffer_, t);
  buffer_ += ",61";
  for (std::size_t slot : column_of_slot_) {
    buffer_ += ',';
    append_shortest(buffer_, values[slot]);
  }
  buffer_ += '\n';
  ++rows_;
}

void TakeRecorder::flush(std::int64_t now_ns, bool force) {
  if (!force && now_ns - last_flush_ns_ < kFlushEveryNs && buffer_.size() < kFlushBytes) return;
  last_flush_ns_ = now_ns;
  write_all();
}

void TakeRecorder::write_all() {
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = errno;
      // What went out ends in a row cut short: back to the last whole row.
      const std::size_t whole = done == 0 ? 0 : buffer_.rfind('\n', done - 1) + 1;  // npos + 1 = 0
      buffer_.clear();
      if (done != whole && (::ftruncate(fd_, written_ + static_cast<off_t>(whole)) != 0 ||
                            ::lseek(fd_, written_ + static_cast<off_t>(whole), SEEK_SET) < 0))
        fail("[live] {}: cannot write the recording: {}; its last row is cut short and could not be removed: {}",
             path_, std::strerror(error), std::strerror(errno));
      written_ += static_cast<off_t>(whole);
      fail("[live] {}: cannot write the recording: {}", path_, std::strerror(error));
    }
    done += static_cast<std::size_t>(n);
  }
  written_ += static_cast<off_t>(done);
  buffer_.clear();
}

}  // namespace mograd
