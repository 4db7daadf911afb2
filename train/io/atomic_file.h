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
// Fault injection (tests only): MOGRAD_CRASH_AT_WRITE=k makes the k-th crash_point() of the
// process raise SIGKILL. The points sit between the steps of every write (each HDF5 dataset
// and attribute, the close, the flush, the rename, the directory's flush), so a test can
// kill a checkpoint write at each of them (tests/cli/crash_safety.sh). Unset, a crash point
// is one load and a branch.
#include <string>

namespace mograd {

// Fails naming `target` when the directory it would go in does not exist (before any work
// whose result could then not be written).
void require_directory_of(const std::string& target);

std::string temporary_path(const std::string& target);

// Flushes `tmp` to disk, renames it over `target` and flushes the directory. On failure
// removes `tmp` and throws mograd::Error naming `target`.
void commit_temporary(const std::string& tmp, const std::string& target);

void crash_point();

}  // namespace mograd
