#include "train/io/hdf5_file.h"

#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>

#include "tensor/error.h"
#include "train/io/atomic_file.h"

namespace mograd::h5 {
namespace {

// Largest dataset read at once: a corrupt or hostile header declaring more is rejected
// before any allocation.
constexpr std::uint64_t kMaxDatasetBytes = 16ULL << 30;

// Silences HDF5's own stderr dumps: its failures are turned into mograd::Error instead.
void quiet_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

// An HDF5 identifier closed by its own close function.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      if (id_ >= 0) close_(id_);
      id_ = other.id_;
      close_ = other.close_;
      other.id_ = -1;
    }
    return *this;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// "/a/b/c" -> {"/a", "/a/b", "/a/b/c"}
std::vector<std::string> prefixes(const std::string& path) {
  std::vector<std::string> out;
  for (std::size_t i = 1; i <= path.size(); ++i)
    if (i == path.size() || path[i] == '/') out.push_back(path.substr(0, i));
  return out;
}

std::string parent_of(const std::string& path) {
  std::size_t slash = path.find_last_of('/');
  return slash == 0 || slash == std::string::npos ? "/" : path.substr(0, slash);
}

std::string describe_type(hid_t type) {
  switch (H5Tget_class(type)) {
    case H5T_INTEGER: return fmt::format("{}-bit integers", 8 * H5Tget_size(type));
    case H5T_FLOAT: return fmt::format("{}-bit floats", 8 * H5Tget_size(type));
    case H5T_STRING: return "strings";
    case H5T_COMPOUND: return "a compound type";
    default: return "another type";
  }
}

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}

herr_t collect_attr(hid_t, const char* name, const H5A_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}

// A header can declare far more than the file holds: HDF5 keeps unwritten chunks implicit,
// so a few kB can declare gigabytes, and loading them would allocate it all for fill values
// (or be killed trying). Uncompressed values must be stored in full; compressed ones may be
// up to 1100 times smaller than they are (deflate's best ratio is about 1032:1).
void check_stored(const std::string& path, const std::string& dataset, hid_t d, std::uint64_t count) {
  Handle type(H5Dget_type(d), H5Tclose);
  const std::uint64_t bytes = count * H5Tget_size(type.get());
  if (bytes == 0) return;
  Handle plist(H5Dget_create_plist(d), H5Pclose);
  const bool filtered = plist.ok() && H5Pget_nfilters(plist.get()) > 0;
  const std::uint64_t stored = H5Dget_storage_size(d);
  if (filtered ? stored < bytes / 1100 : stored < bytes)
    fail("{}: {}: declares {} values ({} bytes) but the file stores {} bytes of them (truncated, or never written)",
         path, dataset, count, bytes, stored);
}

}  // namespace

void File::fail_at(const std::string& object, const std::string& what) const {
  fail("{}: {}: {}", path_, object, what);
}

File File::create(const std::string& path) {
  quiet_hdf5();
  hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) fail("{}: cannot create the file (does its folder exist and is it writable?)", path);
  return File(id, path);
}

File File::open(const std::string& path) {
  quiet_hdf5();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail("{}: is a directory, expected an HDF5 file", path);
  if (!std::filesystem::is_regular_file(path, ec)) fail("{}: no such file", path);
  if (H5Fis_hdf5(path.c_str()) <= 0) fail("{}: not an HDF5 file (or truncated)", path);
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) fail("{}: cannot open the HDF5 file (corrupt or truncated?)", path);
  return File(id, path);
}

File::File(File&& other) noexcept : id_(other.id_), path_(std::move(other.path_)) { other.id_ = -1; }

File& File::operator=(File&& other) noexcept {
  if (this != &other) {
    if (id_ >= 0) H5Fclose(id_);
    id_ = other.id_;
    path_ = std::move(other.path_);
    other.id_ = -1;
  }
  return *this;
}

File::~File() {
  if (id_ >= 0) H5Fclose(id_);
}

void File::close() {
  if (id_ < 0) return;
  crash_point();
  herr_t flushed = H5Fflush(id_, H5F_SCOPE_LOCAL);
  herr_t closed = H5Fclose(id_);
  id_ = -1;
  if (flushed < 0 || closed < 0) fail("{}: could not write the file to disk", path_);
}

bool File::exists(const std::string& object) const {
  if (object == "/") return true;
  for (const std::string& p : prefixes(object))
    if (H5Lexists(id_, p.c_str(), H5P_DEFAULT) <= 0) return false;
  return true;
}

std::vector<std::string> File::list(const std::string& group) const {
  if (!exists(group)) fail_at(group, "no such group");
  Handle g(H5Gopen2(id_, group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok()) fail_at(group, "expected a group");
  std::vector<std::string> names;
  hsize_t idx = 0;
  H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names);
  std::sort(names.begin(), names.end());
  return names;
}

void File::create_group(const std::string& group) {
  for (const std::string& p : prefixes(group)) {
    if (H5Lexists(id_, p.c_str(), H5P_DEFAULT) > 0) continue;
    Handle g(H5Gcreate2(id_, p.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g.ok()) fail_at(p, "cannot create the group");
  }
}

void File::write_tensor(const std::string& dataset, const Tensor& t) {
  crash_point();
  create_group(parent_of(dataset));
  std::vector<hsize_t> dims(t.shape().begin(), t.shape().end());
  Handle space(t.rank() == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(t.rank(), dims.data(), nullptr), H5Sclose);
  hid_t type = t.dtype() == Dtype::f32 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
  Handle d(H5Dcreate2(id_, dataset.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail_at(dataset, "cannot create the dataset (does it exist already?)");
  if (t.numel() > 0 && H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.raw()) < 0)
    fail_at(dataset, "cannot write the dataset");
}

Tensor File::read_tensor(const std::string& dataset) const {
  if (!exists(dataset)) fail_at(dataset, "no such dataset");
  Handle d(H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail_at(dataset, "expected a dataset, found a group");
  Handle type(H5Dget_type(d.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_FLOAT || (H5Tget_size(type.get()) != 4 && H5Tget_size(type.get()) != 8))
    fail_at(dataset, "expected float32 or float64 values, found " + describe_type(type.get()));
  Dtype dtype = H5Tget_size(type.get()) == 4 ? Dtype::f32 : Dtype::f64;
  Handle space(H5Dget_space(d.get()), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > kMaxRank) fail_at(dataset, fmt::format("rank {} is not supported (at most {})", rank, kMaxRank));
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  std::uint64_t n = 1;
  std::vector<std::int64_t> shape;
  for (hsize_t dim : dims) {
    if (dim != 0 && n > kMaxDatasetBytes / dim) fail_at(dataset, "declares more elements than mograd will load");
    n *= dim;
    shape.push_back(static_cast<std::int64_t>(dim));
  }
  if (n * dtype_size(dtype) > kMaxDatasetBytes)
    fail_at(dataset, fmt::format("declares {} elements ({:.1f} GiB), more than mograd will load", n,
                                 static_cast<double>(n * dtype_size(dtype)) / (1ULL << 30)));
  check_stored(path_, dataset, d.get(), n);
  Tensor t = Tensor::empty(Shape(std::span<const std::int64_t>(shape)), dtype);
  hid_t mem = dtype == Dtype::f32 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
  if (n > 0 && H5Dread(d.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.raw()) < 0)
    fail_at(dataset, "cannot read the values (file truncated or corrupt?)");
  return t;
}

namespace {

// Opens a 1-D dataset, checking it exists, is a dataset and has rank 1; returns its length.
hsize_t open_1d(hid_t file, const File& f, const std::string& dataset, Handle& d) {
  if (!f.exists(dataset)) fail("{}: {}: no such dataset", f.path(), dataset);
  d = Handle(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail("{}: {}: expected a dataset, found a group", f.path(), dataset);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1) fail("{}: {}: expected a 1-D dataset, found rank {}", f.path(), dataset, rank);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  if (n > (1ULL << 28)) fail("{}: {}: declares more elements than mograd will load", f.path(), dataset);
  check_stored(f.path(), dataset, d.get(), n);
  return n;
}

}  // namespace

void File::write_1d(const std::string& dataset, std::int64_t type, const void* values, std::size_t count) {
  crash_point();
  create_group(parent_of(dataset));
  hsize_t n = count;
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle d(H5Dcreate2(id_, dataset.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail_at(dataset, "cannot create the dataset");
  if (n && H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values) < 0) fail_at(dataset, "cannot write the dataset");
}

void File::write_u64(const std::string& dataset, const std::vector<std::uint64_t>& values) {
  write_1d(dataset, H5T_NATIVE_UINT64, values.data(), values.size());
}

void File::write_i8(const std::string& dataset, const std::vector<std::int8_t>& values) {
  write_1d(dataset, H5T_NATIVE_INT8, values.data(), values.size());
}

void File::write_i64(const std::string& dataset, const std::vector<std::int64_t>& values) {
  write_1d(dataset, H5T_NATIVE_INT64, values.data(), values.size());
}

std::vector<std::uint64_t> File::read_u64(const std::string& dataset) const {
  Handle d(-1, H5Dclose);
  hsize_t n = open_1d(id_, *this, dataset, d);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_INTEGER) fail_at(dataset, "expected integers, found " + describe_type(type.get()));
  std::vector<std::uint64_t> values(n);
  if (n && H5Dread(d.get(), H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    fail_at(dataset, "cannot read the values");
  return values;
}

std::vector<std::int64_t> File::read_ints(const std::string& dataset) const {
  Handle d(-1, H5Dclose);
  hsize_t n = open_1d(id_, *this, dataset, d);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_INTEGER)
    fail_at(dataset, "expected integers, found " + describe_type(type.get()));
  std::vector<std::int64_t> values(n);
  if (n && H5Dread(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    fail_at(dataset, "cannot read the values (out of range, truncated or corrupt?)");
  return values;
}

void File::write_strings(const std::string& dataset, const std::vector<std::string>& values) {
  crash_point();
  create_group(parent_of(dataset));
  hsize_t n = values.size();
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  std::vector<const char*> ptrs;
  for (const std::string& v : values) ptrs.push_back(v.c_str());
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle d(H5Dcreate2(id_, dataset.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail_at(dataset, "cannot create the dataset");
  if (n && H5Dwrite(d.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
    fail_at(dataset, "cannot write the dataset");
}

std::vector<std::string> File::read_strings(const std::string& dataset) const {
  Handle d(-1, H5Dclose);
  hsize_t n = open_1d(id_, *this, dataset, d);
  Handle type(H5Dget_type(d.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING)
    fail_at(dataset, "expected strings, found " + describe_type(type.get()));
  std::vector<std::string> out;
  out.reserve(n);
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    std::vector<char*> ptrs(n, nullptr);
    if (n && H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
      fail_at(dataset, "cannot read the strings");
    for (char* p : ptrs) {
      out.emplace_back(p ? p : "");
      if (p) H5free_memory(p);
    }
    return out;
  }
  std::size_t width = H5Tget_size(type.get()) + 1;  // room for the terminator (see read_string_attr)
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), width);
  std::vector<char> buf(n * width);
  if (n && H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    fail_at(dataset, "cannot read the strings");
  for (hsize_t i = 0; i < n; ++i) {
    const char* p = buf.data() + i * width;
    out.emplace_back(p, strnlen(p, width));
  }
  return out;
}

std::vector<std::int64_t> File::dataset_shape(const std::string& dataset) const {
  if (!exists(dataset)) fail_at(dataset, "no such dataset");
  Handle d(H5Dopen2(id_, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail_at(dataset, "expected a dataset, found a group");
  Handle space(H5Dget_space(d.get()), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail_at(dataset, "cannot read the shape");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return std::vector<std::int64_t>(dims.begin(), dims.end());
}

bool File::is_group(const std::string& object) const {
  if (!exists(object)) return false;
  Handle g(H5Gopen2(id_, object.c_str(), H5P_DEFAULT), H5Gclose);
  return g.ok();
}

namespace {

// Opens the object an attribute hangs on and (re)creates the attribute.
template <class Write>
void write_attribute(hid_t file, const std::string& path, const std::string& object, const std::string& name, hid_t type,
                     Write write) {
  crash_point();
  Handle obj(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.ok()) fail("{}: {}: no such object to attach attribute '{}' to", path, object, name);
  if (H5Aexists(obj.get(), name.c_str()) > 0) H5Adelete(obj.get(), name.c_str());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj.get(), name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || write(attr.get()) < 0) fail("{}: {}: cannot write attribute '{}'", path, object, name);
}

}  // namespace

void File::write_attr(const std::string& object, const std::string& name, const std::string& value) {
  // Variable-length UTF-8: what h5py writes for a Python str, and reads back as one.
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const char* p = value.c_str();
  write_attribute(id_, path_, object, name, type.get(), [&](hid_t a) { return H5Awrite(a, type.get(), &p); });
}

void File::write_attr(const std::string& object, const std::string& name, std::int64_t value) {
  write_attribute(id_, path_, object, name, H5T_NATIVE_INT64, [&](hid_t a) { return H5Awrite(a, H5T_NATIVE_INT64, &value); });
}

void File::write_attr(const std::string& object, const std::string& name, double value) {
  write_attribute(id_, path_, object, name, H5T_NATIVE_DOUBLE, [&](hid_t a) { return H5Awrite(a, H5T_NATIVE_DOUBLE, &value); });
}

bool File::has_attr(const std::string& object, const std::string& name) const {
  if (!exists(object)) return false;
  return H5Aexists_by_name(id_, object.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<std::string> File::attr_names(const std::string& object) const {
  Handle obj(H5Oopen(id_, object.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.ok()) fail_at(object, "no such object");
  std::vector<std::string> names;
  hsize_t idx = 0;
  H5Aiterate2(obj.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr, &names);
  return names;
}

namespace {

// The attribute, opened, with its type; fails naming what is missing.
struct OpenAttr {
  Handle attr, type;
};

OpenAttr open_attr(hid_t file, const std::string& path, const std::string& object, const std::string& name) {
  if (H5Aexists_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT) <= 0)
    fail("{}: {}: missing attribute '{}'", path, object, name);
  hid_t a = H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  hid_t t = a >= 0 ? H5Aget_type(a) : -1;
  // Every attribute mograd reads is one value, and H5Aread writes all of an attribute's
  // values: an array (h5py writes one for a list) would overflow the one value it is read into.
  hid_t space = a >= 0 ? H5Aget_space(a) : -1;
  const hssize_t values = space >= 0 ? H5Sget_simple_extent_npoints(space) : -1;
  if (space >= 0) H5Sclose(space);
  if (t < 0 || values != 1) {
    if (t >= 0) H5Tclose(t);
    if (a >= 0) H5Aclose(a);
    fail("{}: {}: attribute '{}' should be a single value, found {}", path, object, name,
         values < 0 ? std::string("one that cannot be read") : fmt::format("{} values", values));
  }
  return {Handle(a, H5Aclose), Handle(t, H5Tclose)};
}

}  // namespace

std::string File::read_string_attr(const std::string& object, const std::string& name) const {
  OpenAttr a = open_attr(id_, path_, object, name);
  if (H5Tget_class(a.type.get()) != H5T_STRING)
    fail_at(object, fmt::format("attribute '{}' should be a string, found {}", name, describe_type(a.type.get())));
  if (H5Tis_variable_str(a.type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(a.type.get()));
    char* p = nullptr;
    if (H5Aread(a.attr.get(), mem.get(), &p) < 0 || !p) fail_at(object, fmt::format("cannot read attribute '{}'", name));
    std::string s(p);
    H5free_memory(p);
    return s;
  }
  // One byte more than stored: a null-terminated memory type keeps every stored character
  // (a fixed-length, null-padded string that fills its width has no terminator of its own).
  std::size_t n = H5Tget_size(a.type.get()) + 1;
  std::string s(n, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), n);
  if (H5Aread(a.attr.get(), mem.get(), s.data()) < 0) fail_at(object, fmt::format("cannot read attribute '{}'", name));
  s.erase(std::find(s.begin(), s.end(), '\0'), s.end());
  return s;
}

std::int64_t File::read_int_attr(const std::string& object, const std::string& name) const {
  OpenAttr a = open_attr(id_, path_, object, name);
  if (H5Tget_class(a.type.get()) != H5T_INTEGER)
    fail_at(object, fmt::format("attribute '{}' should be an integer, found {}", name, describe_type(a.type.get())));
  std::int64_t v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_INT64, &v) < 0) fail_at(object, fmt::format("cannot read attribute '{}'", name));
  return v;
}

double File::read_double_attr(const std::string& object, const std::string& name) const {
  OpenAttr a = open_attr(id_, path_, object, name);
  H5T_class_t cls = H5Tget_class(a.type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    fail_at(object, fmt::format("attribute '{}' should be a number, found {}", name, describe_type(a.type.get())));
  double v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, &v) < 0) fail_at(object, fmt::format("cannot read attribute '{}'", name));
  return v;
}

void write_atomically(const std::string& path, const std::function<void(File&)>& fill) {
  require_directory_of(path);
  const std::string tmp = temporary_path(path);
  try {
    File f = File::create(tmp);
    fill(f);
    f.close();
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  commit_temporary(tmp, path);
}

}  // namespace mograd::h5
