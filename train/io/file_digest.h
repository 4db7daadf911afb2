#pragma once
// A 64-bit FNV-1a digest of a file's bytes, in hex, with its size: enough to tell two copies
// of a file apart (a dataset copied to each machine of an MPI job, the binary itself), not
// meant to resist anyone forging a collision.
#include <string>

namespace mograd {

// Fails naming `path` when it cannot be read.
std::string file_digest(const std::string& path);

}  // namespace mograd
