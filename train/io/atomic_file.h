#pragma once
// What every atomic write shares (HDF5 files, text files): a temporary file beside the
// target, flushed to disk, renamed over the target, and the directory flushed so the
// rename itself survives a power cut. A reader (or a crash, or `kill -9`) sees the old file
// or the new one, never half of one.
//
// Temporary files are named "<target>.tmp.<pid>": a run killed mid-write leaves one behind,
// which nothing ever reads (readers open the target only) and which the next successful
// write of the same target removes once its process is gone.
//
// What is replaced is what the target's path leads to: a symbolic link is followed (the file
// it points to is written atomically, the link is kept), a character device or a FIFO
// (/dev/null, /dev/stdout, a pipe) is written in place, every write checked (/dev/full gives
// "No space left on device"), and a directory, block device or socket is refused. Nothing
// that is not a regular file is ever renamed over.
//
// Fault injection (tests only): MOGRAD_CRASH_AT_WRITE=k makes the k-th crash_point() of the
// process raise SIGKILL. The points sit between the steps of every write (each HDF5 dataset
// and attribute, the close, the flush, the rename, the directory's flush), so a test can
// kill a checkpoint write at each of them (tests/cli/crash_safety.sh). Unset, a crash point
// is one load and a branch.
#include <string>
#include <string_view>

namespace mograd {

struct OutputDestination {
  std::string path;  // the file renamed over: the target, or where its symbolic links lead
  bool in_place;     // a character device or FIFO: written through, not replaced
};

// Fails naming `target` when it is something no output may be written over (a directory, a
// block device, a socket, a loop of links).
OutputDestination output_destination(const std::string& target);

// Fails naming `target` when the directory it would go in does not exist (before any work
// whose result could then not be written).
void require_directory_of(const std::string& target);

// Fails naming `target` and `why` when it is a device or FIFO: for outputs that must be files
// (a training's checkpoint, resumed from, with side files beside it).
void require_replaceable(const std::string& target, std::string_view why);

std::string temporary_path(const std::string& target);

// Flushes `tmp` to disk, renames it over `target` (where its links lead) and flushes the
// directory; or, for a device or FIFO, copies it in. On failure removes `tmp` and throws
// mograd::Error naming `target`.
void commit_temporary(const std::string& tmp, const std::string& target);

void crash_point();

}  // namespace mograd
