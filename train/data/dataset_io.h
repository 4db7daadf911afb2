#pragma once
// Reading and writing mograd sequence datasets (the HDF5 format described in sequence.h).
// read_dataset validates everything and fails with one mograd::Error naming the file, the
// path inside it and what was expected; write_dataset validates too and writes atomically.
#include <string>

#include "train/data/sequence.h"

namespace mograd {

inline constexpr const char* kDatasetFormat = "mograd.sequences";
inline constexpr std::int64_t kDatasetVersion = 1;

Dataset read_dataset(const std::string& path);
void write_dataset(const std::string& path, const Dataset& dataset);

// The checks read_dataset applies, for a dataset built in memory (e.g. by an importer);
// `where` names it in the error (a file name, say).
void validate_dataset(const Dataset& dataset, const std::string& where);

}  // namespace mograd
