// Sequence datasets: round trips, uniform sampling from fps, one clear error per bad file,
// and the two halves of the h5py interop tests (see tests/train/h5py_interop.py).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <set>

#include "tests/support/test_support.h"
#include "tensor/ops_elementwise.h"
#include "train/data/dataset_io.h"
#include "train/face/rig.h"
#include "train/io/hdf5_file.h"

namespace mograd {
namespace {

using test::error_of;
namespace fs = std::filesystem;

using DatasetIo = test::TempDirTest;

// The dataset both interop directions use; h5py_interop.py writes and checks the same.
Dataset interop_dataset() {
  Dataset d;
  d.channels = {"jawOpen", "mouthClose", "eyeBlinkLeft"};
  RigData rig;
  rig.neutral = Tensor::empty(Shape{4, 3});
  for (int i = 0; i < 12; ++i) rig.neutral.data<float>()[i] = 0.5f * static_cast<float>(i);
  rig.deltas = Tensor::empty(Shape{3, 4, 3});
  for (int i = 0; i < 36; ++i) rig.deltas.data<float>()[i] = 0.01f * static_cast<float>(i);
  rig.distances = {{"lipGap", 0, 1, 'y', "loss"}, {"jawDrop", 2, 3, 'z', "control"}};
  d.rig = rig;

  Sequence a;
  a.id = "s1_take1";
  a.subject = "s1";
  a.split = "train";
  a.group = "speech";
  a.fps = 30.0;
  a.time = Tensor::from({0.0, 0.03, 0.07, 0.1, 0.14, 0.2}, Shape{6}, Dtype::f64);
  a.clean = Tensor::empty(Shape{6, 3});
  a.noisy = Tensor::empty(Shape{6, 3});
  for (int i = 0; i < 6; ++i)
    for (int c = 0; c < 3; ++c) {
      a.clean.data<float>()[i * 3 + c] = 0.1f * static_cast<float>(i) + static_cast<float>(c);
      a.noisy.data<float>()[i * 3 + c] = a.clean.data<float>()[i * 3 + c] + 0.01f;
    }
  a.visemes = {0, 1, 1, 2, 2, 3};

  Sequence b;
  b.id = "s2_take1";
  b.subject = "s2";
  b.split = "test";
  b.group = "performance";
  b.fps = 25.0;  // no time stamps: uniform sampling
  b.clean = Tensor::empty(Shape{4, 3});
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) b.clean.data<float>()[i * 3 + c] = -static_cast<float>(i * c);
  d.sequences = {a, b};
  return d;
}

void expect_interop(const Dataset& d) {
  Dataset e = interop_dataset();
  EXPECT_EQ(d.channels, e.channels);
  ASSERT_TRUE(d.rig.has_value());
  EXPECT_EQ(d.rig->neutral.to_vector(), e.rig->neutral.to_vector());
  EXPECT_EQ(d.rig->deltas.to_vector(), e.rig->deltas.to_vector());
  EXPECT_EQ(d.rig->deltas.shape(), e.rig->deltas.shape());
  // A file without /rig/correctives is a linear rig, as every file before them.
  EXPECT_TRUE(d.rig->correctives.empty());
  EXPECT_FALSE(d.rig->corrective_deltas.defined());
  ASSERT_EQ(d.rig->distances.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(d.rig->distances[i].name, e.rig->distances[i].name);
    EXPECT_EQ(d.rig->distances[i].vertex_a, e.rig->distances[i].vertex_a);
    EXPECT_EQ(d.rig->distances[i].vertex_b, e.rig->distances[i].vertex_b);
    EXPECT_EQ(d.rig->distances[i].axis, e.rig->distances[i].axis);
    EXPECT_EQ(d.rig->distances[i].role, e.rig->distances[i].role);
  }
  ASSERT_EQ(d.sequences.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Sequence &s = d.sequences[i], &x = e.sequences[i];
    EXPECT_EQ(s.id, x.id);
    EXPECT_EQ(s.subject, x.subject);
    EXPECT_EQ(s.split, x.split);
    EXPECT_EQ(s.group, x.group);
    EXPECT_DOUBLE_EQ(s.fps, x.fps);
    EXPECT_EQ(s.clean.dtype(), Dtype::f32);
    EXPECT_EQ(s.clean.shape(), x.clean.shape());
    EXPECT_EQ(s.clean.to_vector(), x.clean.to_vector());
    EXPECT_EQ(s.noisy.defined(), x.noisy.defined());
    if (x.noisy.defined()) {
      EXPECT_EQ(s.noisy.to_vector(), x.noisy.to_vector());
    }
    EXPECT_EQ(s.visemes, x.visemes);
    ASSERT_TRUE(s.time.defined());
    EXPECT_EQ(s.time.dtype(), Dtype::f64);
  }
  EXPECT_EQ(d.sequences[0].time.to_vector(), e.sequences[0].time.to_vector());
  std::vector<double> t = d.sequences[1].time.to_vector();
  ASSERT_EQ(t.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(t[i], i / 25.0);
}

TEST_F(DatasetIo, RoundTrip) {
  write_dataset(path("d.h5"), interop_dataset());
  expect_interop(read_dataset(path("d.h5")));
  EXPECT_FALSE(fs::exists(path("d.h5") + ".tmp." + std::to_string(::getpid())));
}

TEST_F(DatasetIo, RoundTripWithoutRigOrOptionalTracks) {
  Dataset d;
  d.channels = {"a"};
  Sequence s;
  s.id = "x";
  s.fps = 60;
  s.clean = Tensor::from({1, 2, 3}, Shape{3, 1});
  d.sequences = {s};
  write_dataset(path("d.h5"), d);
  Dataset r = read_dataset(path("d.h5"));
  EXPECT_FALSE(r.rig.has_value());
  ASSERT_EQ(r.sequences.size(), 1u);
  EXPECT_FALSE(r.sequences[0].noisy.defined());
  EXPECT_TRUE(r.sequences[0].visemes.empty());
  EXPECT_DOUBLE_EQ(r.sequences[0].time.to_vector()[2], 2.0 / 60);
}

TEST_F(DatasetIo, RoundTripWithCorrectivesAndEuclideanDistances) {
  Dataset d = interop_dataset();
  d.rig->distances.push_back({"span", 0, 3, 'e', "control"});
  d.rig->correctives = {{0, 1}, {2, 0}};
  d.rig->corrective_deltas = test::random_tensor({2, 4, 3}, 4, -0.3, 0.3, Dtype::f32);
  write_dataset(path("d.h5"), d);
  const Dataset r = read_dataset(path("d.h5"));
  ASSERT_EQ(r.rig->correctives.size(), 2u);
  EXPECT_EQ(r.rig->correctives[1].channel_a, 2);
  EXPECT_EQ(r.rig->correctives[1].channel_b, 0);
  EXPECT_EQ(r.rig->corrective_deltas.shape(), Shape({2, 4, 3}));
  EXPECT_EQ(r.rig->corrective_deltas.to_vector(), d.rig->corrective_deltas.to_vector());
  EXPECT_EQ(r.rig->distances.back().axis, 'e');
  // The rig read back measures the same distances.
  const Rig written = Rig::from_data(*d.rig, d.channels), read = Rig::from_data(*r.rig, r.channels);
  const Tensor w = test::random_tensor({5, 3}, 6, 0.0, 1.0, Dtype::f32);
  EXPECT_EQ(max_abs_diff(read.distances(w), written.distances(w)), 0.0);
}

TEST_F(DatasetIo, WriteRejectsBadDatasets) {
  Dataset d = interop_dataset();
  d.sequences[0].noisy = Tensor::zeros(Shape{5, 3});
  std::string e = error_of([&] { write_dataset(path("d.h5"), d); });
  EXPECT_NE(e.find("/sequences/s1_take1/noisy"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(path("d.h5")));
  d = interop_dataset();
  d.sequences[1].fps = 0;  // neither time nor fps
  e = error_of([&] { write_dataset(path("d.h5"), d); });
  EXPECT_NE(e.find("fps"), std::string::npos) << e;
}

// Writes a valid file with h5::File directly, leaving out the paths in `skip` (so that a
// test can put a bad one in their place), then lets `extra` add to it.
void write_raw(const std::string& file, const std::set<std::string>& skip,
               const std::function<void(h5::File&)>& extra = {}) {
  h5::File f = h5::File::create(file);
  auto want = [&](const std::string& p) { return !skip.count(p); };
  if (want("format")) f.write_attr("/", "format", std::string("mograd.sequences"));
  if (want("version")) f.write_attr("/", "version", std::int64_t{1});
  if (want("/channels")) f.write_strings("/channels", {"a", "b"});
  if (want("/sequences")) {
    f.create_group("/sequences/s");
    f.write_attr("/sequences/s", "subject", std::string("p1"));
    f.write_attr("/sequences/s", "split", std::string("train"));
    if (want("fps")) f.write_attr("/sequences/s", "fps", 30.0);
    if (want("/sequences/s/clean")) f.write_tensor("/sequences/s/clean", Tensor::zeros(Shape{3, 2}));
    if (want("/sequences/s/noisy")) f.write_tensor("/sequences/s/noisy", Tensor::ones(Shape{3, 2}));
    if (want("/sequences/s/time"))
      f.write_tensor("/sequences/s/time", Tensor::from({0.0, 0.1, 0.2}, Shape{3}, Dtype::f64));
    if (want("/sequences/s/visemes")) f.write_i8("/sequences/s/visemes", {0, 1, 2});
  }
  if (extra) extra(f);
  f.close();
}

// The error read_dataset gives, checked to name the file and `object`.
std::string read_error(const std::string& file, const std::string& object) {
  std::string e = error_of([&] { read_dataset(file); });
  EXPECT_NE(e.find(file), std::string::npos) << e;
  EXPECT_NE(e.find(object), std::string::npos) << e;
  return e;
}

#define EXPECT_HAS(haystack, needle) EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)

TEST_F(DatasetIo, ReadsARawFile) {
  write_raw(path("ok.h5"), {});
  Dataset d = read_dataset(path("ok.h5"));
  ASSERT_EQ(d.sequences.size(), 1u);
  EXPECT_EQ(d.sequences[0].subject, "p1");
  EXPECT_EQ(d.sequences[0].group, "");
}

TEST_F(DatasetIo, TimeFromFps) {
  write_raw(path("d.h5"), {"/sequences/s/time"});
  Dataset d = read_dataset(path("d.h5"));
  std::vector<double> t = d.sequences[0].time.to_vector();
  EXPECT_DOUBLE_EQ(t[1], 1.0 / 30);
  EXPECT_DOUBLE_EQ(t[2], 2.0 / 30);
  write_raw(path("e.h5"), {"/sequences/s/time", "fps"});
  EXPECT_HAS(read_error(path("e.h5"), "/sequences/s"), "fps");
}

TEST_F(DatasetIo, FpsFromTimeWhenAbsent) {
  write_raw(path("d.h5"), {"fps"});
  EXPECT_NEAR(read_dataset(path("d.h5")).sequences[0].fps, 10.0, 1e-9);
}

TEST_F(DatasetIo, MissingFile) { EXPECT_HAS(error_of([&] { read_dataset(path("nope.h5")); }), "nope.h5"); }

TEST_F(DatasetIo, FormatAndVersion) {
  write_raw(path("a.h5"), {"format"});
  EXPECT_HAS(read_error(path("a.h5"), "/"), "format");
  write_raw(path("b.h5"), {"format"}, [](h5::File& f) { f.write_attr("/", "format", std::string("other.thing")); });
  EXPECT_HAS(read_error(path("b.h5"), "/"), "other.thing");
  write_raw(path("c.h5"), {"version"}, [](h5::File& f) { f.write_attr("/", "version", std::int64_t{2}); });
  EXPECT_HAS(read_error(path("c.h5"), "/"), "version 2");
  write_raw(path("d.h5"), {"version"});
  EXPECT_HAS(read_error(path("d.h5"), "/"), "version");
}

TEST_F(DatasetIo, MissingGroupsAndDatasets) {
  write_raw(path("a.h5"), {"/channels"});
  EXPECT_HAS(read_error(path("a.h5"), "/channels"), "missing");
  write_raw(path("b.h5"), {"/sequences"});
  EXPECT_HAS(read_error(path("b.h5"), "/sequences"), "missing group");
  write_raw(path("c.h5"), {"/sequences/s/clean"});
  EXPECT_HAS(read_error(path("c.h5"), "/sequences/s/clean"), "missing dataset");
  write_raw(path("d.h5"), {}, [](h5::File& f) { f.write_tensor("/rig/neutral", Tensor::zeros(Shape{2, 3})); });
  EXPECT_HAS(read_error(path("d.h5"), "/rig/deltas"), "missing dataset");
}

TEST_F(DatasetIo, WrongRank) {
  write_raw(path("a.h5"), {"/sequences/s/clean"},
            [](h5::File& f) { f.write_tensor("/sequences/s/clean", Tensor::zeros(Shape{6})); });
  EXPECT_HAS(read_error(path("a.h5"), "/sequences/s/clean"), "expected rank 2");
  write_raw(path("b.h5"), {"/sequences/s/time"},
            [](h5::File& f) { f.write_tensor("/sequences/s/time", Tensor::zeros(Shape{3, 1}, Dtype::f64)); });
  EXPECT_HAS(read_error(path("b.h5"), "/sequences/s/time"), "expected rank 1");
  write_raw(path("c.h5"), {}, [](h5::File& f) { f.write_tensor("/rig/deltas", Tensor::zeros(Shape{2, 3})); });
  EXPECT_HAS(read_error(path("c.h5"), "/rig/deltas"), "expected rank 3");
}

TEST_F(DatasetIo, ChannelCountMismatch) {
  write_raw(path("a.h5"), {"/sequences/s/clean", "/sequences/s/noisy"},
            [](h5::File& f) { f.write_tensor("/sequences/s/clean", Tensor::zeros(Shape{3, 4})); });
  std::string e = read_error(path("a.h5"), "/sequences/s/clean");
  EXPECT_HAS(e, "expected 2 channels");
  EXPECT_HAS(e, "/channels");
  write_raw(path("b.h5"), {}, [](h5::File& f) { f.write_tensor("/rig/deltas", Tensor::zeros(Shape{3, 4, 3})); });
  EXPECT_HAS(read_error(path("b.h5"), "/rig/deltas"), "C = 2");
}

TEST_F(DatasetIo, NoisyShapeMismatch) {
  write_raw(path("a.h5"), {"/sequences/s/noisy"},
            [](h5::File& f) { f.write_tensor("/sequences/s/noisy", Tensor::zeros(Shape{2, 2})); });
  EXPECT_HAS(read_error(path("a.h5"), "/sequences/s/noisy"), "expected the shape of clean [3, 2], found [2, 2]");
}

TEST_F(DatasetIo, NonFiniteValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  write_raw(path("a.h5"), {"/sequences/s/clean"},
            [&](h5::File& f) { f.write_tensor("/sequences/s/clean", Tensor::from({0, 0, 0, nan, 0, 0}, Shape{3, 2})); });
  EXPECT_HAS(read_error(path("a.h5"), "/sequences/s/clean"), "frame 1, channel 1");
  write_raw(path("b.h5"), {"/sequences/s/noisy"},
            [&](h5::File& f) { f.write_tensor("/sequences/s/noisy", Tensor::from({0, 0, 0, 0, inf, 0}, Shape{3, 2})); });
  EXPECT_HAS(read_error(path("b.h5"), "/sequences/s/noisy"), "finite");
  write_raw(path("c.h5"), {"/sequences/s/time"}, [&](h5::File& f) {
    f.write_tensor("/sequences/s/time", Tensor::from({0.0, nan, 0.2}, Shape{3}, Dtype::f64));
  });
  EXPECT_HAS(read_error(path("c.h5"), "/sequences/s/time"), "finite");
}

TEST_F(DatasetIo, NonIncreasingTime) {
  write_raw(path("a.h5"), {"/sequences/s/time"}, [](h5::File& f) {
    f.write_tensor("/sequences/s/time", Tensor::from({0.0, 0.1, 0.1}, Shape{3}, Dtype::f64));
  });
  EXPECT_HAS(read_error(path("a.h5"), "/sequences/s/time"), "strictly increasing");
  write_raw(path("b.h5"), {"/sequences/s/time"}, [](h5::File& f) {
    f.write_tensor("/sequences/s/time", Tensor::from({0.0, 0.1}, Shape{2}, Dtype::f64));
  });
  EXPECT_HAS(read_error(path("b.h5"), "/sequences/s/time"), "expected shape [3]");
}

TEST_F(DatasetIo, VisemesLengthMismatch) {
  write_raw(path("a.h5"), {"/sequences/s/visemes"}, [](h5::File& f) { f.write_i8("/sequences/s/visemes", {0, 1}); });
  EXPECT_HAS(read_error(path("a.h5"), "/sequences/s/visemes"), "expected 3 values");
  write_raw(path("b.h5"), {"/sequences/s/visemes"},
            [](h5::File& f) { f.write_tensor("/sequences/s/visemes", Tensor::zeros(Shape{3})); });
  EXPECT_HAS(read_error(path("b.h5"), "/sequences/s/visemes"), "expected integers");
}

TEST_F(DatasetIo, BadAttributesAndRigTable) {
  write_raw(path("a.h5"), {}, [](h5::File& f) { f.write_attr("/sequences/s", "split", std::string("holdout")); });
  EXPECT_HAS(read_error(path("a.h5"), "/sequences/s"), "holdout");
  write_raw(path("b.h5"), {}, [](h5::File& f) {
    f.write_tensor("/rig/neutral", Tensor::zeros(Shape{2, 3}));
    f.write_tensor("/rig/deltas", Tensor::zeros(Shape{2, 2, 3}));
    f.write_strings("/rig/distances/name", {"d"});
    f.write_i64("/rig/distances/vertex_a", {0});
    f.write_i64("/rig/distances/vertex_b", {5});
    f.write_strings("/rig/distances/axis", {"y"});
    f.write_strings("/rig/distances/role", {"loss"});
  });
  EXPECT_HAS(read_error(path("b.h5"), "/rig/distances"), "vertex indices in [0, 2)");
}

TEST_F(DatasetIo, BadCorrectives) {
  auto rig = [](h5::File& f, std::vector<std::int64_t> a, std::vector<std::int64_t> b, const Shape& deltas) {
    f.write_tensor("/rig/deltas", Tensor::zeros(Shape{2, 2, 3}));
    f.write_i64("/rig/correctives/channel_a", a);
    f.write_i64("/rig/correctives/channel_b", b);
    if (deltas.rank() > 0) f.write_tensor("/rig/corrective_deltas", Tensor::zeros(deltas));
  };
  write_raw(path("a.h5"), {}, [&](h5::File& f) { rig(f, {0}, {2}, Shape{1, 2, 3}); });
  EXPECT_HAS(read_error(path("a.h5"), "/rig/correctives (row 0)"), "expected channel indices in [0, 2) (the length of /channels), found 0 and 2");
  write_raw(path("b.h5"), {}, [&](h5::File& f) { rig(f, {1}, {1}, Shape{1, 2, 3}); });
  EXPECT_HAS(read_error(path("b.h5"), "/rig/correctives (row 0)"), "expected two different channels");
  write_raw(path("c.h5"), {}, [&](h5::File& f) { rig(f, {0, 1}, {1}, Shape{1, 2, 3}); });
  EXPECT_HAS(read_error(path("c.h5"), "/rig/correctives/channel_b"), "expected 2 rows");
  write_raw(path("d.h5"), {}, [&](h5::File& f) { rig(f, {0}, {1}, Shape{}); });
  EXPECT_HAS(read_error(path("d.h5"), "/rig/corrective_deltas"), "missing dataset (expected [K, V, 3] with K = 1");
  write_raw(path("e.h5"), {}, [&](h5::File& f) { rig(f, {0}, {1}, Shape{2, 2, 3}); });
  EXPECT_HAS(read_error(path("e.h5"), "/rig/corrective_deltas"), "expected shape [K, V, 3] with K = 1");
  write_raw(path("f.h5"), {}, [&](h5::File& f) {
    f.write_tensor("/rig/deltas", Tensor::zeros(Shape{2, 2, 3}));
    f.write_tensor("/rig/corrective_deltas", Tensor::zeros(Shape{1, 2, 3}));
  });
  EXPECT_HAS(read_error(path("f.h5"), "/rig/corrective_deltas"), "found without /rig/correctives");
}

TEST_F(DatasetIo, DuplicateOrNoChannels) {
  write_raw(path("a.h5"), {"/channels"}, [](h5::File& f) { f.write_strings("/channels", {"a", "a"}); });
  EXPECT_HAS(read_error(path("a.h5"), "/channels"), "appears twice");
  write_raw(path("b.h5"), {"/channels"}, [](h5::File& f) { f.write_tensor("/channels", Tensor::zeros(Shape{2})); });
  EXPECT_HAS(read_error(path("b.h5"), "/channels"), "expected strings");
}

// Interop halves, registered only by ctest's h5py_interop.* fixtures, which name the file in
// the environment.
TEST(H5pyInterop, ReadsPythonFile) {
  const char* in = std::getenv("MOGRAD_H5PY_IN");
  ASSERT_NE(in, nullptr) << "MOGRAD_H5PY_IN names the file h5py wrote (run through ctest -R h5py)";
  expect_interop(read_dataset(in));
}

TEST(H5pyInterop, WritesFileForPython) {
  const char* out = std::getenv("MOGRAD_H5PY_OUT");
  ASSERT_NE(out, nullptr) << "MOGRAD_H5PY_OUT names the file for h5py to check (run through ctest -R h5py)";
  write_dataset(out, interop_dataset());
}

}  // namespace
}  // namespace mograd
