#pragma once
// A small RAII layer over the HDF5 C API: the datasets and attributes mograd's files use
// (tensors, strings, integers), with errors that name the file, the path inside it and what
// was expected. HDF5's own error printing is switched off; its failures become mograd::Error.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "tensor/tensor.h"

namespace mograd::h5 {

class File {
 public:
  // Creates (or truncates) a file for writing.
  static File create(const std::string& path);
  // Opens an existing file read-only.
  static File open(const std::string& path);
  File(File&& other) noexcept;
  File& operator=(File&& other) noexcept;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File();

  const std::string& path() const { return path_; }
  bool exists(const std::string& object) const;  // a group or dataset at this path
  // Names directly inside a group, sorted.
  std::vector<std::string> list(const std::string& group) const;

  // Creates a group and any missing parents (nothing if it exists).
  void create_group(const std::string& group);

  // Datasets. Intermediate groups are created as needed.
  void write_tensor(const std::string& dataset, const Tensor& t);
  // A float32 or float64 dataset of any rank up to kMaxRank, as a tensor of its own dtype.
  Tensor read_tensor(const std::string& dataset) const;
  void write_u64(const std::string& dataset, const std::vector<std::uint64_t>& values);
  std::vector<std::uint64_t> read_u64(const std::string& dataset) const;
  // 1-D integer datasets stored as int8 / int64; read_ints accepts any integer type and
  // converts (HDF5 fails, and so do we, on values that do not fit int64).
  void write_i8(const std::string& dataset, const std::vector<std::int8_t>& values);
  void write_i64(const std::string& dataset, const std::vector<std::int64_t>& values);
  std::vector<std::int64_t> read_ints(const std::string& dataset) const;
  // 1-D string datasets, written as variable-length UTF-8 (h5py's str); read_strings also
  // accepts fixed-length strings (numpy 'S' arrays).
  void write_strings(const std::string& dataset, const std::vector<std::string>& values);
  std::vector<std::string> read_strings(const std::string& dataset) const;
  // The shape of a dataset without reading it; fails naming the path when it is missing.
  std::vector<std::int64_t> dataset_shape(const std::string& dataset) const;
  bool is_group(const std::string& object) const;

  // Attributes on a group or dataset ("/" is the root).
  void write_attr(const std::string& object, const std::string& name, const std::string& value);
  void write_attr(const std::string& object, const std::string& name, std::int64_t value);
  void write_attr(const std::string& object, const std::string& name, double value);
  bool has_attr(const std::string& object, const std::string& name) const;
  std::string read_string_attr(const std::string& object, const std::string& name) const;
  std::int64_t read_int_attr(const std::string& object, const std::string& name) const;
  double read_double_attr(const std::string& object, const std::string& name) const;
  std::vector<std::string> attr_names(const std::string& object) const;

  // Flushes and closes (also done by the destructor, which cannot report errors).
  void close();

 private:
  File(std::int64_t id, std::string path) : id_(id), path_(std::move(path)) {}
  [[noreturn]] void fail_at(const std::string& object, const std::string& what) const;
  // A 1-D dataset of `count` values of the HDF5 native type `type`.
  void write_1d(const std::string& dataset, std::int64_t type, const void* values, std::size_t count);

  std::int64_t id_ = -1;
  std::string path_;
};

// Writes `path` atomically: `fill` writes a temporary file beside it, which is flushed to
// disk and then renamed over `path`. A crash at any point leaves either the old file or
// the new one, never a partial file.
void write_atomically(const std::string& path, const std::function<void(File&)>& fill);

}  // namespace mograd::h5
