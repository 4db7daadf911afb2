#include "train/data/dataset_io.h"

#include <cmath>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <set>

#include "tensor/error.h"
#include "tensor/ops_elementwise.h"
#include "train/data/finite_frames.h"
#include "train/io/hdf5_file.h"

namespace mograd {
namespace {

// Above any camera's or tracker's rate; beyond it a rate is a corrupt attribute.
constexpr double kMaxDatasetFps = 10000;

// Names where a problem is: "<file>: <path inside>: <what was expected>".
struct Where {
  std::string file;
  [[noreturn]] void bad(const std::string& object, const std::string& what) const {
    fail("{}: {}: {}", file, object, what);
  }
};

std::string shape_str(const Tensor& t) { return fmt::format("[{}]", fmt::join(t.shape().begin(), t.shape().end(), ", ")); }
std::string shape_str(const std::vector<std::int64_t>& s) { return fmt::format("[{}]", fmt::join(s, ", ")); }

void check_finite(const Where& w, const std::string& obj, const Tensor& t) {
  auto [i, value] = first_non_finite(t);
  if (i >= 0) w.bad(obj, fmt::format("expected finite values, found {} at element {}", value, i));
}

// A sequence's tracks and time stamps, the place said as every animation file says it.
void check_finite_frames(const Where& w, const std::string& obj, const Tensor& t, const std::vector<std::string>& channels) {
  const std::string bad = first_non_finite_frame(t, channels);
  if (!bad.empty()) w.bad(obj, "expected finite values, found " + bad);
}

bool valid_split(const std::string& s) { return s.empty() || s == "train" || s == "val" || s == "test"; }

void check_rig(const Where& w, const RigData& rig, std::int64_t channels) {
  if (!rig.deltas.defined()) w.bad("/rig/deltas", "missing dataset (expected [C, V, 3] displacement per blendshape)");
  const Tensor& d = rig.deltas;
  if (d.rank() != 3 || d.shape()[0] != channels || d.shape()[2] != 3)
    w.bad("/rig/deltas", fmt::format("expected shape [C, V, 3] with C = {} (the length of /channels), found {}", channels,
                                     shape_str(d)));
  check_finite(w, "/rig/deltas", d);
  std::int64_t v = d.shape()[1];
  if (rig.neutral.defined()) {
    if (rig.neutral.rank() != 2 || rig.neutral.shape()[0] != v || rig.neutral.shape()[1] != 3)
      w.bad("/rig/neutral", fmt::format("expected shape [V, 3] with V = {} (as in /rig/deltas), found {}", v,
                                        shape_str(rig.neutral)));
    check_finite(w, "/rig/neutral", rig.neutral);
  } else if (!rig.distances.empty()) {
    w.bad("/rig/neutral", "missing dataset (expected [V, 3] landmark positions: /rig/distances needs them)");
  }
  for (std::size_t i = 0; i < rig.distances.size(); ++i) {
    const RigDistance& r = rig.distances[i];
    std::string obj = fmt::format("/rig/distances (row {}, '{}')", i, r.name);
    if (r.vertex_a < 0 || r.vertex_a >= v || r.vertex_b < 0 || r.vertex_b >= v)
      w.bad(obj, fmt::format("expected vertex indices in [0, {}), found {} and {}", v, r.vertex_a, r.vertex_b));
    if (r.axis != 'x' && r.axis != 'y' && r.axis != 'z' && r.axis != 'e')
      w.bad(obj, fmt::format("expected axis x, y, z or e (Euclidean), found '{}'", r.axis));
    if (r.role != "loss" && r.role != "control" && r.role != "control_upper")
      w.bad(obj, fmt::format("expected role 'loss', 'control' or 'control_upper', found '{}'", r.role));
  }
  const auto k = static_cast<std::int64_t>(rig.correctives.size());
  for (std::int64_t i = 0; i < k; ++i) {
    const RigCorrective& c = rig.correctives[i];
    const std::string obj = fmt::format("/rig/correctives (row {})", i);
    if (c.channel_a < 0 || c.channel_a >= channels || c.channel_b < 0 || c.channel_b >= channels)
      w.bad(obj, fmt::format("expected channel indices in [0, {}) (the length of /channels), found {} and {}", channels,
                             c.channel_a, c.channel_b));
    if (c.channel_a == c.channel_b)
      w.bad(obj, fmt::format("expected two different channels, found channel {} twice", c.channel_a));
  }
  if (k == 0 && rig.corrective_deltas.defined())
    w.bad("/rig/corrective_deltas", "found without /rig/correctives (expected the channel pair of each corrective)");
  if (k > 0) {
    const Tensor& cd = rig.corrective_deltas;
    if (!cd.defined())
      w.bad("/rig/corrective_deltas", fmt::format("missing dataset (expected [K, V, 3] with K = {}, the rows of /rig/correctives)", k));
    if (cd.rank() != 3 || cd.shape()[0] != k || cd.shape()[1] != v || cd.shape()[2] != 3)
      w.bad("/rig/corrective_deltas",
            fmt::format("expected shape [K, V, 3] with K = {} (the rows of /rig/correctives) and V = {} (as in /rig/deltas), "
                        "found {}",
                        k, v, shape_str(cd)));
    check_finite(w, "/rig/corrective_deltas", cd);
  }
}

void check_sequence(const Where& w, const Sequence& s, const std::vector<std::string>& names) {
  const auto channels = static_cast<std::int64_t>(names.size());
  const std::string obj = "/sequences/" + s.id;
  if (s.id.empty() || s.id.find('/') != std::string::npos)
    w.bad(obj, "expected a non-empty sequence id without '/'");
  if (!s.clean.defined()) w.bad(obj + "/clean", "missing dataset (expected [T, C] float32 ground truth)");
  if (s.clean.rank() != 2)
    w.bad(obj + "/clean", fmt::format("expected rank 2 ([T, C]), found rank {} {}", s.clean.rank(), shape_str(s.clean)));
  const std::int64_t t = s.clean.shape()[0];
  if (s.clean.shape()[1] != channels)
    w.bad(obj + "/clean", fmt::format("expected {} channels (the length of /channels), found {} {}", channels,
                                      s.clean.shape()[1], shape_str(s.clean)));
  if (t == 0) w.bad(obj + "/clean", "expected at least one frame, found none");
  check_finite_frames(w, obj + "/clean", s.clean, names);
  if (s.noisy.defined()) {
    if (s.noisy.rank() != 2 || s.noisy.shape()[0] != t || s.noisy.shape()[1] != channels)
      w.bad(obj + "/noisy",
            fmt::format("expected the shape of clean {}, found {}", shape_str(s.clean), shape_str(s.noisy)));
    check_finite_frames(w, obj + "/noisy", s.noisy, names);
  }
  if (s.time.defined()) {
    if (s.time.rank() != 1 || s.time.shape()[0] != t)
      w.bad(obj + "/time", fmt::format("expected shape [{}] (one time stamp per frame of clean), found {}", t,
                                       shape_str(s.time)));
    check_finite_frames(w, obj + "/time", s.time, names);
    std::vector<double> ts = s.time.to_vector();
    for (std::int64_t i = 1; i < t; ++i)
      if (!(ts[i] > ts[i - 1]))
        w.bad(obj + "/time", fmt::format("expected strictly increasing time stamps, found t[{}] = {} after t[{}] = {}", i,
                                         ts[i], i - 1, ts[i - 1]));
  } else if (!(s.fps > 0) || !std::isfinite(s.fps)) {
    w.bad(obj, "missing dataset 'time' and no positive attribute 'fps' (expected [T] float64 seconds, or fps for "
               "uniform sampling)");
  }
  if (!std::isfinite(s.fps) || s.fps < 0 || s.fps > kMaxDatasetFps)
    w.bad(obj, fmt::format("attribute 'fps' should be a frame rate in (0, {:g}] frames per second, found {}",
                           kMaxDatasetFps, s.fps));
  if (!s.visemes.empty() && static_cast<std::int64_t>(s.visemes.size()) != t)
    w.bad(obj + "/visemes", fmt::format("expected {} values (one per frame of clean), found {}", t, s.visemes.size()));
  if (!valid_split(s.split))
    w.bad(obj, fmt::format("attribute 'split' should be train, val or test, found '{}'", s.split));
}

// Channels and rig: everything but the sequences.
void check_header(const Where& w, const Dataset& d) {
  if (d.channels.empty()) w.bad("/channels", "expected at least one channel name, found none");
  std::set<std::string> seen;
  for (const std::string& c : d.channels)
    if (!seen.insert(c).second) w.bad("/channels", fmt::format("channel '{}' appears twice", c));
  if (d.rig) check_rig(w, *d.rig, static_cast<std::int64_t>(d.channels.size()));
}

void check_dataset(const Where& w, const Dataset& d) {
  check_header(w, d);
  std::set<std::string> ids;
  for (const Sequence& s : d.sequences) {
    if (!ids.insert(s.id).second) w.bad("/sequences/" + s.id, "sequence id appears twice");
    check_sequence(w, s, d.channels);
  }
}

// Reads a float dataset of the expected rank as `dtype`, checking the rank before loading.
Tensor read_float(const h5::File& f, const Where& w, const std::string& obj, int rank, Dtype dtype, const char* expected) {
  if (!f.exists(obj)) w.bad(obj, fmt::format("missing dataset (expected {})", expected));
  if (f.is_group(obj)) w.bad(obj, fmt::format("expected a dataset ({}), found a group", expected));
  std::vector<std::int64_t> shape = f.dataset_shape(obj);
  if (static_cast<int>(shape.size()) != rank)
    w.bad(obj, fmt::format("expected rank {} ({}), found rank {} {}", rank, expected, shape.size(), shape_str(shape)));
  Tensor t = f.read_tensor(obj);
  return t.dtype() == dtype ? t : t.to(dtype);
}

std::string read_opt_string(const h5::File& f, const std::string& obj, const std::string& name) {
  return f.has_attr(obj, name) ? f.read_string_attr(obj, name) : std::string();
}

// The file's format and version attributes, or an error naming what it found.
void check_format(const h5::File& f, const Where& w) {
  if (!f.has_attr("/", "format"))
    w.bad("/", fmt::format("missing attribute 'format' (expected \"{}\": is this a mograd dataset?)", kDatasetFormat));
  std::string format = f.read_string_attr("/", "format");
  if (format != kDatasetFormat)
    w.bad("/", fmt::format("attribute 'format' is \"{}\", expected \"{}\"", format, kDatasetFormat));
  if (!f.has_attr("/", "version")) w.bad("/", fmt::format("missing attribute 'version' (expected {})", kDatasetVersion));
  std::int64_t version = f.read_int_attr("/", "version");
  if (version != kDatasetVersion)
    w.bad("/", fmt::format("version {} is not supported (this mograd reads version {})", version, kDatasetVersion));
}

// /rig/distances: the distance table, one row per distance, its columns as 1-D datasets.
void read_rig_distances(const h5::File& f, const Where& w, RigData& rig) {
  const std::string g = "/rig/distances";
  if (!f.is_group(g)) w.bad(g, "expected a group of 1-D datasets name, vertex_a, vertex_b, axis, role");
  for (const char* col : {"name", "vertex_a", "vertex_b", "axis", "role"})
    if (!f.exists(g + "/" + col)) w.bad(g + "/" + col, "missing dataset (a column of the distance table)");
  std::vector<std::string> names = f.read_strings(g + "/name"), axes = f.read_strings(g + "/axis"),
                           roles = f.read_strings(g + "/role");
  std::vector<std::int64_t> va = f.read_ints(g + "/vertex_a"), vb = f.read_ints(g + "/vertex_b");
  const std::size_t n = names.size();
  for (auto [col, size] : {std::pair{"axis", axes.size()}, {"role", roles.size()}, {"vertex_a", va.size()},
                           {"vertex_b", vb.size()}})
    if (size != n)
      w.bad(g + "/" + col, fmt::format("expected {} rows (as many as {}/name), found {}", n, g, size));
  for (std::size_t i = 0; i < n; ++i) {
    if (axes[i].size() != 1) w.bad(g + "/axis", fmt::format("row {}: expected x, y, z or e, found '{}'", i, axes[i]));
    rig.distances.push_back({names[i], va[i], vb[i], axes[i][0], roles[i]});
  }
}

// /rig/correctives: the pairs of channels each corrective shape multiplies.
void read_rig_correctives(const h5::File& f, const Where& w, RigData& rig) {
  const std::string g = "/rig/correctives";
  if (!f.is_group(g)) w.bad(g, "expected a group of 1-D int64 datasets channel_a, channel_b");
  for (const char* col : {"channel_a", "channel_b"})
    if (!f.exists(g + "/" + col)) w.bad(g + "/" + col, "missing dataset (a column of the corrective table)");
  const std::vector<std::int64_t> ca = f.read_ints(g + "/channel_a"), cb = f.read_ints(g + "/channel_b");
  if (cb.size() != ca.size())
    w.bad(g + "/channel_b", fmt::format("expected {} rows (as many as {}/channel_a), found {}", ca.size(), g, cb.size()));
  for (std::size_t i = 0; i < ca.size(); ++i) rig.correctives.push_back({ca[i], cb[i]});
}

RigData read_rig(const h5::File& f, const Where& w) {
  RigData rig;
  rig.deltas = read_float(f, w, "/rig/deltas", 3, Dtype::f32, "[C, V, 3] displacement per blendshape");
  if (f.exists("/rig/neutral")) rig.neutral = read_float(f, w, "/rig/neutral", 2, Dtype::f32, "[V, 3] landmark positions");
  if (f.exists("/rig/distances")) read_rig_distances(f, w, rig);
  if (f.exists("/rig/correctives")) read_rig_correctives(f, w, rig);
  if (f.exists("/rig/corrective_deltas"))
    rig.corrective_deltas = read_float(f, w, "/rig/corrective_deltas", 3, Dtype::f32, "[K, V, 3] displacement per corrective");
  return rig;
}

// One sequence's group `obj`, checked against the dataset's channels.
Sequence read_sequence(const h5::File& f, const Where& w, const std::string& obj, const std::string& id,
                       const std::vector<std::string>& channel_names) {
  const auto channels = static_cast<std::int64_t>(channel_names.size());
  if (!f.is_group(obj)) w.bad(obj, "expected a group (clean, noisy, time, visemes), found a dataset");
  Sequence s;
  s.id = id;
  s.subject = read_opt_string(f, obj, "subject");
  s.split = read_opt_string(f, obj, "split");
  s.group = read_opt_string(f, obj, "group");
  if (f.has_attr(obj, "fps")) {
    s.fps = f.read_double_attr(obj, "fps");
    // A rate no capture has (0, 1e19) would reach the trainers as windows of 0 or 2 frames.
    if (!(s.fps > 0 && s.fps <= kMaxDatasetFps))
      w.bad(obj, fmt::format("attribute 'fps' should be a frame rate in (0, {:g}] frames per second, found {}",
                             kMaxDatasetFps, s.fps));
  }
  s.clean = read_float(f, w, obj + "/clean", 2, Dtype::f32, "[T, C] float32 ground truth");
  if (s.clean.shape()[1] != channels)
    w.bad(obj + "/clean", fmt::format("expected {} channels (the length of /channels), found {} {}", channels,
                                      s.clean.shape()[1], shape_str(s.clean)));
  const std::int64_t t = s.clean.shape()[0];
  if (f.exists(obj + "/noisy")) s.noisy = read_float(f, w, obj + "/noisy", 2, Dtype::f32, "[T, C] float32, like clean");
  if (f.exists(obj + "/time")) {
    s.time = read_float(f, w, obj + "/time", 1, Dtype::f64, "[T] float64 seconds");
  } else if (s.fps > 0 && std::isfinite(s.fps)) {
    s.time = Tensor::empty(Shape{t}, Dtype::f64);
    for (std::int64_t i = 0; i < t; ++i) s.time.data<double>()[i] = static_cast<double>(i) / s.fps;
  }
  if (f.exists(obj + "/visemes")) {
    std::vector<std::int64_t> v = f.read_ints(obj + "/visemes");
    for (std::size_t i = 0; i < v.size(); ++i)
      if (v[i] < -128 || v[i] > 127) w.bad(obj + "/visemes", fmt::format("value {} at frame {} does not fit int8", v[i], i));
    s.visemes.assign(v.begin(), v.end());
    if (s.visemes.empty() && t > 0)
      w.bad(obj + "/visemes", fmt::format("expected {} values (one per frame of clean), found 0", t));
  }
  check_sequence(w, s, channel_names);
  // Without attribute fps, the nominal rate is the mean one of the time stamps.
  if (!f.has_attr(obj, "fps") && t > 1) {
    const double* ts = s.time.data<double>();
    s.fps = static_cast<double>(t - 1) / (ts[t - 1] - ts[0]);
  }
  return s;
}

}  // namespace

void validate_dataset(const Dataset& dataset, const std::string& where) { check_dataset(Where{where}, dataset); }

Dataset read_dataset(const std::string& path) {
  h5::File f = h5::File::open(path);
  const Where w{path};
  check_format(f, w);
  Dataset d;
  if (!f.exists("/channels")) w.bad("/channels", "missing dataset (expected [C] strings, the blendshape names)");
  d.channels = f.read_strings("/channels");
  if (f.exists("/rig")) d.rig = read_rig(f, w);
  check_header(w, d);
  if (!f.exists("/sequences") || !f.is_group("/sequences"))
    w.bad("/sequences", "missing group (expected one subgroup per sequence)");
  for (const std::string& id : f.list("/sequences"))
    d.sequences.push_back(read_sequence(f, w, "/sequences/" + id, id, d.channels));
  return d;  // each sequence was checked as it was read (HDF5 names are unique)
}

void write_dataset(const std::string& path, const Dataset& d) {
  check_dataset(Where{path + " (being written)"}, d);
  h5::write_atomically(path, [&](h5::File& f) {
    f.write_attr("/", "format", std::string(kDatasetFormat));
    f.write_attr("/", "version", kDatasetVersion);
    f.write_strings("/channels", d.channels);
    if (d.rig) {
      const RigData& r = *d.rig;
      if (r.neutral.defined()) f.write_tensor("/rig/neutral", r.neutral.to(Dtype::f32));
      f.write_tensor("/rig/deltas", r.deltas.to(Dtype::f32));
      if (!r.distances.empty()) {
        std::vector<std::string> names, axes, roles;
        std::vector<std::int64_t> va, vb;
        for (const RigDistance& x : r.distances) {
          names.push_back(x.name);
          axes.emplace_back(1, x.axis);
          roles.push_back(x.role);
          va.push_back(x.vertex_a);
          vb.push_back(x.vertex_b);
        }
        f.write_strings("/rig/distances/name", names);
        f.write_i64("/rig/distances/vertex_a", va);
        f.write_i64("/rig/distances/vertex_b", vb);
        f.write_strings("/rig/distances/axis", axes);
        f.write_strings("/rig/distances/role", roles);
      }
      if (!r.correctives.empty()) {
        std::vector<std::int64_t> ca, cb;
        for (const RigCorrective& c : r.correctives) {
          ca.push_back(c.channel_a);
          cb.push_back(c.channel_b);
        }
        f.write_i64("/rig/correctives/channel_a", ca);
        f.write_i64("/rig/correctives/channel_b", cb);
        f.write_tensor("/rig/corrective_deltas", r.corrective_deltas.to(Dtype::f32));
      }
    }
    f.create_group("/sequences");
    for (const Sequence& s : d.sequences) {
      const std::string obj = "/sequences/" + s.id;
      f.write_tensor(obj + "/clean", s.clean.dtype() == Dtype::f32 ? s.clean : s.clean.to(Dtype::f32));
      if (s.noisy.defined()) f.write_tensor(obj + "/noisy", s.noisy.dtype() == Dtype::f32 ? s.noisy : s.noisy.to(Dtype::f32));
      if (s.time.defined()) f.write_tensor(obj + "/time", s.time.dtype() == Dtype::f64 ? s.time : s.time.to(Dtype::f64));
      if (!s.visemes.empty()) f.write_i8(obj + "/visemes", s.visemes);
      f.write_attr(obj, "subject", s.subject);
      f.write_attr(obj, "split", s.split);
      f.write_attr(obj, "group", s.group);
      if (s.fps > 0) f.write_attr(obj, "fps", s.fps);
    }
  });
}

}  // namespace mograd
