#pragma once
// Structure-aware HDF5 input for the fuzz targets. The fuzzer's bytes do not become the file
// itself: they choose, object by object, what a *valid* HDF5 file written with the HDF5 C API
// holds. Mutating raw HDF5 bytes mostly exercises libhdf5's own parser (which mograd cannot
// fix, and which is known to crash on corrupt files); this way every input reaches mograd's
// validation, which must never crash whatever a well-formed file declares. There is no
// raw-bytes HDF5 target: it was not tried here, and what it would fuzz is libhdf5 1.10's
// parser, whose crashes on corrupt files mograd can neither fix nor catch (truncated files
// are refused where H5Fis_hdf5 or H5Fopen fails: tests/cli/bad_input.py).
//
// Each choice is "what the reader expects" most of the time, and otherwise a wrong dtype,
// rank or shape, a huge declared size with no data behind it, NaN/Inf/huge values, a string
// where a number belongs, an array where a scalar attribute belongs, a fixed-length string
// of any width, or nothing at all.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace mograd::fuzz {

// A per-process temporary file for the input; removed by the destructor. With
// MOGRAD_FUZZ_KEEP=<file>, the HDF5 file goes there and stays: how a finding becomes a
// regression input (tests/fuzz/regressions/, replayed by the ordinary test suite, which
// needs neither clang nor the fuzzer), e.g.
//   MOGRAD_FUZZ_KEEP=tests/fuzz/regressions/dataset/<what>.h5 build-fuzz/tests/fuzz/fuzz_dataset crash-<sha1>
class TempPath {
 public:
  explicit TempPath(const char* stem) {
    const char* keep = std::getenv("MOGRAD_FUZZ_KEEP");
    const char* dir = std::getenv("TMPDIR");
    keep_ = keep && *keep;
    path_ = keep_ ? std::string(keep)
                  : std::string(dir && *dir ? dir : "/tmp") + "/mograd_fuzz_" + stem + "_" + std::to_string(::getpid()) + ".h5";
  }
  ~TempPath() {
    if (!keep_) std::remove(path_.c_str());
  }
  const std::string& str() const { return path_; }

 private:
  std::string path_;
  bool keep_ = false;
};

class H5Writer {
 public:
  H5Writer(FuzzedDataProvider& in, const std::string& path) : in_(in) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  }
  ~H5Writer() { close(); }
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;
  bool ok() const { return file_ >= 0; }
  void close() {
    if (lcpl_ >= 0) H5Pclose(lcpl_);
    if (half_ >= 0) H5Tclose(half_);
    if (file_ >= 0) H5Fclose(file_);
    file_ = lcpl_ = half_ = -1;
  }

  // True with probability percent/100 (false once the input is used up).
  bool chance(int percent) { return in_.remaining_bytes() > 0 && in_.ConsumeIntegralInRange<int>(0, 99) < percent; }
  FuzzedDataProvider& in() { return in_; }

  // A name for an object or a string value: `good` most of the time, else fuzzed text.
  std::string text(const std::string& good, int mutate_percent = 10) {
    if (!chance(mutate_percent)) return good;
    switch (in_.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: return std::string();
      case 1: return good + good;
      default: return in_.ConsumeRandomLengthString(24);
    }
  }

  // Groups (parents created as needed).
  void group(const std::string& path) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t g = H5Gcreate2(file_, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (g >= 0) H5Gclose(g);
    H5Pclose(lcpl);
  }

  // Attributes. Mostly the value given, as the expected type; otherwise another type, an
  // array of several values, a fixed-length string, or no attribute at all.
  void string_attr(const std::string& obj, const std::string& name, const std::string& value) {
    switch (mutation(90)) {
      case 0: return write_string_attr(obj, name, text(value), /*fixed=*/false, 1);
      case 1: return write_string_attr(obj, name, text(value, 50), /*fixed=*/true, 1);
      case 2: return write_string_attr(obj, name, value, in_.ConsumeBool(), in_.ConsumeIntegralInRange<int>(0, 5));
      case 3: return write_number_attr(obj, name, H5T_NATIVE_INT64, 1, 1);
      case 4: return;
      default: return write_number_attr(obj, name, H5T_NATIVE_DOUBLE, 2.5, in_.ConsumeIntegralInRange<int>(0, 5));
    }
  }
  void int_attr(const std::string& obj, const std::string& name, std::int64_t value) {
    switch (mutation(90)) {
      case 0: return write_number_attr(obj, name, H5T_NATIVE_INT64, static_cast<double>(value), 1);
      case 1: return write_number_attr(obj, name, pick_int_type(), number(static_cast<double>(value)), 1);
      case 2: return write_number_attr(obj, name, H5T_NATIVE_INT64, number(static_cast<double>(value)),
                                       in_.ConsumeIntegralInRange<int>(0, 5));
      case 3: return write_string_attr(obj, name, std::to_string(value), in_.ConsumeBool(), 1);
      case 4: return;
      default: return write_number_attr(obj, name, H5T_NATIVE_DOUBLE, number(static_cast<double>(value)), 1);
    }
  }
  void double_attr(const std::string& obj, const std::string& name, double value) {
    switch (mutation(90)) {
      case 0: return write_number_attr(obj, name, H5T_NATIVE_DOUBLE, value, 1);
      case 1: return write_number_attr(obj, name, H5T_NATIVE_DOUBLE, number(value), 1);
      case 2: return write_number_attr(obj, name, H5T_NATIVE_FLOAT, number(value), in_.ConsumeIntegralInRange<int>(0, 5));
      case 3: return write_string_attr(obj, name, "fast", in_.ConsumeBool(), 1);
      case 4: return;
      default: return write_number_attr(obj, name, pick_int_type(), number(value), 1);
    }
  }

  // A numeric dataset: mostly `shape` and `type`, values near `typical` (some NaN/Inf/huge).
  // A declared size past kMaxWritten elements is created without data (HDF5 stores nothing
  // until written: a small file that declares a huge dataset).
  void numbers(const std::string& path, std::vector<hsize_t> shape, hid_t type, double typical = 0.5) {
    if (chance(8)) type = pick_any_type();
    if (chance(8)) shape = mutate_shape(shape);
    std::uint64_t n = 1;
    for (hsize_t d : shape) n = d == 0 ? 0 : (n > (1ULL << 50) / d ? (1ULL << 50) : n * d);
    std::vector<double> values;
    if (n <= kMaxWritten) {
      values.resize(n);
      // Mostly finite values near `typical` (so that the reader goes on past them); sometimes
      // NaN, Inf, huge or tiny ones among them. Time stamps: increasing, unless not.
      const bool wild = chance(15), sorted = chance(70);
      for (std::uint64_t i = 0; i < n; ++i) {
        const double v = wild ? number(typical) : typical + (in_.ConsumeIntegral<std::uint8_t>() - 128.0) / 256.0;
        values[i] = sorted ? static_cast<double>(i + 1) * typical + (v - typical) * (wild ? 1.0 : 0.01) : v;
      }
    }
    if (H5Tget_class(type) == H5T_STRING) {
      std::vector<std::string> s;
      for (double v : values) s.push_back(std::to_string(v));
      write_strings(path, s, shape, false);
      return;
    }
    hid_t space = shape.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (!shape.empty() && n > 0 && chance(10)) {  // chunked and compressed, as h5py may write
      std::vector<hsize_t> chunk(shape.size());
      for (std::size_t i = 0; i < shape.size(); ++i) chunk[i] = std::min<hsize_t>(shape[i], 64);
      H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
      H5Pset_deflate(dcpl, 1);
    }
    hid_t d = H5Dcreate2(file_, path.c_str(), type, space, lcpl(), dcpl, H5P_DEFAULT);
    if (d >= 0 && !values.empty() && !chance(3)) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    if (d >= 0) H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
  }

  // A 1-D string dataset: mostly `values` as variable-length UTF-8; else fixed-length of
  // some width, with values changed, dropped or repeated, or numbers instead.
  void strings(const std::string& path, std::vector<std::string> values) {
    if (chance(10)) {
      numbers(path, {values.size()}, H5T_NATIVE_INT64);
      return;
    }
    for (std::string& v : values) v = text(v, 5);
    if (chance(5) && !values.empty()) values.push_back(values[0]);
    if (chance(5) && !values.empty()) values.pop_back();
    std::vector<hsize_t> shape{values.size()};
    if (chance(5)) shape = mutate_shape(shape);
    write_strings(path, values, shape, chance(15));
  }

  // A 1-D integer dataset: mostly int64 `values`; sometimes other types or values.
  void ints(const std::string& path, const std::vector<std::int64_t>& values) {
    std::vector<double> v(values.begin(), values.end());
    for (double& x : v)
      if (chance(3)) x = number(x);
    hid_t type = chance(15) ? pick_any_type() : H5T_NATIVE_INT64;
    std::vector<hsize_t> shape{v.size()};
    if (chance(5)) shape = mutate_shape(shape);
    std::uint64_t n = 1;
    for (hsize_t d : shape) n = d == 0 ? 0 : (n > (1ULL << 50) / d ? (1ULL << 50) : n * d);
    if (n != v.size() || H5Tget_class(type) == H5T_STRING) {
      numbers(path, shape, type == H5T_NATIVE_INT64 ? H5T_NATIVE_INT8 : type, 1);
      return;
    }
    hid_t space = H5Screate_simple(1, shape.data(), nullptr);
    hid_t d = H5Dcreate2(file_, path.c_str(), type, space, lcpl(), H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0 && !v.empty()) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    if (d >= 0) H5Dclose(d);
    H5Sclose(space);
  }

  // A number near `typical`: mostly small steps from it, sometimes NaN, ±Inf, 0, huge,
  // tiny, negative or an integer's extremes.
  double number(double typical) {
    const std::uint8_t b = in_.ConsumeIntegral<std::uint8_t>();
    switch (b) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -std::numeric_limits<double>::infinity();
      case 3: return 0.0;
      case 4: return 1e300;
      case 5: return -1e300;
      case 6: return 4e38;  // past float32
      case 7: return 1e-310;
      case 8: return 9.3e18;  // past int64
      case 9: return -9.3e18;
      case 10: return in_.ConsumeFloatingPoint<double>();
      default: return typical + (static_cast<double>(b) - 128.0) / 32.0;
    }
  }

 private:
  static constexpr std::uint64_t kMaxWritten = 1 << 14;

  // 0 with probability `keep` percent, else 1..5 (a mutation of the caller's choosing).
  int mutation(int keep) { return chance(keep) || in_.remaining_bytes() == 0 ? 0 : in_.ConsumeIntegralInRange<int>(1, 5); }

  hid_t lcpl() {
    if (lcpl_ < 0) {
      lcpl_ = H5Pcreate(H5P_LINK_CREATE);
      H5Pset_create_intermediate_group(lcpl_, 1);
    }
    return lcpl_;
  }

  hid_t pick_int_type() {
    static const hid_t* types[] = {&H5T_NATIVE_INT8_g, &H5T_NATIVE_UINT8_g, &H5T_NATIVE_INT32_g, &H5T_NATIVE_UINT64_g,
                                   &H5T_NATIVE_INT64_g};
    return *types[in_.ConsumeIntegralInRange<std::size_t>(0, std::size(types) - 1)];
  }
  hid_t pick_any_type() {
    switch (in_.ConsumeIntegralInRange<int>(0, 4)) {
      case 0: return H5T_NATIVE_FLOAT;
      case 1: return H5T_NATIVE_DOUBLE;
      case 2: return H5T_NATIVE_HALF_OR_DOUBLE();
      case 3: return H5T_C_S1;  // strings (see numbers())
      default: return pick_int_type();
    }
  }
  // A 16-bit float where HDF5 1.10 has none: a little-endian IEEE type built by hand.
  hid_t H5T_NATIVE_HALF_OR_DOUBLE() {
    if (half_ < 0) {
      half_ = H5Tcopy(H5T_IEEE_F32LE);
      H5Tset_fields(half_, 15, 10, 5, 0, 10);
      H5Tset_size(half_, 2);
      H5Tset_ebias(half_, 15);
    }
    return half_;
  }

  std::vector<hsize_t> mutate_shape(std::vector<hsize_t> shape) {
    switch (in_.ConsumeIntegralInRange<int>(0, 3)) {
      case 0:  // another rank
        shape.resize(in_.ConsumeIntegralInRange<std::size_t>(0, 5), 1);
        break;
      case 1:  // a huge dimension, no data behind it
        if (!shape.empty()) shape[in_.ConsumeIntegralInRange<std::size_t>(0, shape.size() - 1)] = hsize_t{1} << in_.ConsumeIntegralInRange<int>(20, 40);
        break;
      default:  // a dimension off by a little, or 0
        if (!shape.empty()) {
          hsize_t& d = shape[in_.ConsumeIntegralInRange<std::size_t>(0, shape.size() - 1)];
          d = in_.ConsumeBool() ? 0 : d + in_.ConsumeIntegralInRange<hsize_t>(0, 3) - (d > 0 ? 1 : 0);
        }
    }
    return shape;
  }

  void write_strings(const std::string& path, const std::vector<std::string>& values, const std::vector<hsize_t>& shape,
                     bool fixed) {
    std::uint64_t n = 1;
    for (hsize_t d : shape) n = d == 0 ? 0 : (n > (1ULL << 50) / d ? (1ULL << 50) : n * d);
    hid_t type = H5Tcopy(H5T_C_S1);
    std::size_t width = 1;
    for (const std::string& v : values) width = std::max(width, v.size());
    if (fixed) {
      width = in_.ConsumeBool() ? width : in_.ConsumeIntegralInRange<std::size_t>(1, 40);
      H5Tset_size(type, width);
      H5Tset_strpad(type, in_.ConsumeBool() ? H5T_STR_NULLPAD : H5T_STR_SPACEPAD);
    } else {
      H5Tset_size(type, H5T_VARIABLE);
    }
    H5Tset_cset(type, in_.ConsumeBool() ? H5T_CSET_UTF8 : H5T_CSET_ASCII);
    hid_t space = shape.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr);
    hid_t d = H5Dcreate2(file_, path.c_str(), type, space, lcpl(), H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0 && n == values.size() && n > 0) {
      if (fixed) {
        std::vector<char> buf(n * width, '\0');
        for (std::size_t i = 0; i < n; ++i) values[i].copy(buf.data() + i * width, std::min(width, values[i].size()));
        H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
      } else {
        std::vector<const char*> ptrs;
        for (const std::string& v : values) ptrs.push_back(v.c_str());
        H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data());
      }
    }
    if (d >= 0) H5Dclose(d);
    H5Sclose(space);
    H5Tclose(type);
  }

  // `count` copies of a string attribute (count 1: a scalar; 0: a null dataspace).
  void write_string_attr(const std::string& obj, const std::string& name, const std::string& value, bool fixed, int count) {
    hid_t type = H5Tcopy(H5T_C_S1);
    const std::size_t width = std::max<std::size_t>(1, fixed && in_.ConsumeBool() ? in_.ConsumeIntegralInRange<std::size_t>(1, 12)
                                                                                    : value.size());
    H5Tset_size(type, fixed ? width : H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    std::vector<char> fixed_buf(width * std::max(count, 1), '\0');
    std::vector<const char*> ptrs(std::max(count, 1), value.c_str());
    for (int i = 0; i < std::max(count, 1); ++i) value.copy(fixed_buf.data() + i * width, std::min(width, value.size()));
    attribute(obj, name, type, count, fixed ? static_cast<const void*>(fixed_buf.data()) : ptrs.data());
    H5Tclose(type);
  }

  void write_number_attr(const std::string& obj, const std::string& name, hid_t type, double value, int count) {
    std::vector<double> v(std::max(count, 1), value);
    hid_t t = H5Tcopy(type);
    attribute(obj, name, t, count, v.data(), H5T_NATIVE_DOUBLE);
    H5Tclose(t);
  }

  void attribute(const std::string& obj, const std::string& name, hid_t type, int count, const void* data,
                 hid_t mem_type = -1) {
    hid_t o = H5Oopen(file_, obj.c_str(), H5P_DEFAULT);
    if (o < 0) return;
    hsize_t dims = static_cast<hsize_t>(count);
    hid_t space = count == 1 && !chance(5) ? H5Screate(H5S_SCALAR)
                  : count == 0             ? H5Screate(H5S_NULL)
                                           : H5Screate_simple(1, &dims, nullptr);
    if (H5Aexists(o, name.c_str()) > 0) H5Adelete(o, name.c_str());
    hid_t a = H5Acreate2(o, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) {
      if (count > 0) H5Awrite(a, mem_type >= 0 ? mem_type : type, data);
      H5Aclose(a);
    }
    H5Sclose(space);
    H5Oclose(o);
  }

  FuzzedDataProvider& in_;
  hid_t file_ = -1;
  hid_t lcpl_ = -1;
  hid_t half_ = -1;
};

}  // namespace mograd::fuzz
