// HDF5 files and checkpoints: round trips, atomic writes, clear errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "layers/linear.h"
#include "train/io/checkpoint.h"
#include "train/io/hdf5_file.h"
#include "tests/support/test_support.h"

namespace mograd {
namespace {

using test::error_of;
using test::random_tensor;

namespace fs = std::filesystem;

using test::TempDirTest;

Checkpoint sample_checkpoint(Module& m) {
  Checkpoint c;
  c.model = "tiny";
  c.config = {{"hidden", "4"}, {"note", "a b c"}};
  c.weights = m.state_dict();
  c.optimizer = {{"adam.step", Tensor::scalar(3.0, Dtype::f64)}};
  c.step = 42;
  c.epoch = 3;
  Generator g(9);
  g.normal();  // leaves a spare normal in the state
  c.rng = g.state();
  return c;
}

using Hdf5 = TempDirTest;

TEST_F(Hdf5, TensorsAndAttributesRoundTrip) {
  std::string p = path("a.h5");
  Generator g(1);
  Tensor f32 = rand_normal({2, 3, 4}, 0, 1, g), f64 = rand_normal({5}, 0, 1, g, Dtype::f64);
  {
    h5::File f = h5::File::create(p);
    f.write_tensor("/x/y/f32", f32);
    f.write_tensor("/f64", f64);
    f.write_tensor("/scalar", Tensor::scalar(2.5, Dtype::f64));
    f.write_attr("/", "name", std::string("mograd"));
    f.write_attr("/x", "count", std::int64_t{-7});
    f.write_attr("/f64", "rate", 0.125);
    f.close();
  }
  h5::File f = h5::File::open(p);
  EXPECT_EQ(f.read_tensor("/x/y/f32").to_vector(), f32.to_vector());
  EXPECT_EQ(f.read_tensor("/x/y/f32").shape(), f32.shape());
  EXPECT_EQ(f.read_tensor("/f64").dtype(), Dtype::f64);
  EXPECT_EQ(f.read_tensor("/scalar").rank(), 0);
  EXPECT_EQ(f.read_string_attr("/", "name"), "mograd");
  EXPECT_EQ(f.read_int_attr("/x", "count"), -7);
  EXPECT_EQ(f.read_double_attr("/f64", "rate"), 0.125);
  EXPECT_EQ(f.list("/x"), (std::vector<std::string>{"y"}));
}

TEST_F(Hdf5, ErrorsNameTheFileAndThePath) {
  std::string p = path("b.h5");
  {
    h5::File f = h5::File::create(p);
    f.write_u64("/ints", {1, 2, 3});
    f.close();
  }
  h5::File f = h5::File::open(p);
  std::string msg = error_of([&] { f.read_tensor("/ints"); });
  EXPECT_NE(msg.find(p), std::string::npos) << msg;
  EXPECT_NE(msg.find("/ints"), std::string::npos) << msg;
  EXPECT_NE(msg.find("float32 or float64"), std::string::npos) << msg;
  msg = error_of([&] { f.read_tensor("/nothing/here"); });
  EXPECT_NE(msg.find("/nothing/here"), std::string::npos) << msg;
  msg = error_of([&] { f.read_string_attr("/", "format"); });
  EXPECT_NE(msg.find("missing attribute 'format'"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { h5::File::open(path("absent.h5")); }).find("no such file"), std::string::npos);
  std::ofstream(path("text.h5")) << "not hdf5";
  EXPECT_NE(error_of([&] { h5::File::open(path("text.h5")); }).find("not an HDF5 file"), std::string::npos);
}

TEST_F(Hdf5, AtomicWriteKeepsTheOldFileWhenTheNewOneFails) {
  std::string p = path("c.h5");
  h5::write_atomically(p, [](h5::File& f) { f.write_attr("/", "v", std::int64_t{1}); });
  EXPECT_THROW(h5::write_atomically(p,
                                    [](h5::File& f) {
                                      f.write_attr("/", "v", std::int64_t{2});
                                      throw Error("interrupted");
                                    }),
               Error);
  EXPECT_EQ(h5::File::open(p).read_int_attr("/", "v"), 1);
  for (const auto& entry : fs::directory_iterator(dir_))  // no temporary left behind
    EXPECT_EQ(entry.path().filename(), "c.h5");
}

using Checkpoints = TempDirTest;

TEST_F(Checkpoints, RoundTripEverything) {
  Generator g(1);
  Linear m(3, 4, g);
  Checkpoint c = sample_checkpoint(m);
  save_checkpoint(path("m.h5"), c);
  Checkpoint r = load_checkpoint(path("m.h5"), "tiny");
  EXPECT_EQ(r.model, "tiny");
  EXPECT_EQ(r.config, c.config);
  EXPECT_EQ(r.step, 42);
  EXPECT_EQ(r.epoch, 3);
  ASSERT_TRUE(r.rng.has_value());
  Generator a(0), b(0);
  a.set_state(*c.rng);
  b.set_state(*r.rng);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.normal(), b.normal());  // the spare normal too
  EXPECT_EQ(r.optimizer.at("adam.step").item(), 3.0);
  Generator other(2);
  Linear fresh(3, 4, other);
  load_weights(fresh, r, path("m.h5"));
  EXPECT_EQ(fresh.weight().value().to_vector(), m.weight().value().to_vector());
}

TEST_F(Checkpoints, RejectAnotherModelAShapeMismatchAndNonCheckpoints) {
  Generator g(1);
  Linear m(3, 4, g);
  save_checkpoint(path("m.h5"), sample_checkpoint(m));
  std::string msg = error_of([&] { load_checkpoint(path("m.h5"), "cleaner"); });
  EXPECT_NE(msg.find("'tiny' model, expected a 'cleaner'"), std::string::npos) << msg;
  Linear wider(3, 5, g);
  msg = error_of([&] { load_weights(wider, load_checkpoint(path("m.h5")), path("m.h5")); });
  EXPECT_NE(msg.find(path("m.h5")), std::string::npos) << msg;
  EXPECT_NE(msg.find("'bias' is [4]"), std::string::npos) << msg;  // the first mismatch, by name
  EXPECT_NE(msg.find("[5]"), std::string::npos) << msg;
  h5::write_atomically(path("plain.h5"), [](h5::File& f) { f.write_attr("/", "format", std::string("something.else")); });
  EXPECT_NE(error_of([&] { load_checkpoint(path("plain.h5")); }).find("not a mograd checkpoint"), std::string::npos);
}

// A NaN weight is refused at writing (the reader would refuse the file), and nothing is
// written; negative counters are refused at reading, naming the attribute.
TEST_F(Checkpoints, NonFiniteWeightsAreNotWrittenNegativeCountersNotRead) {
  Generator g(1);
  Linear m(3, 4, g);
  Checkpoint c = sample_checkpoint(m);
  c.weights.at("weight") = c.weights.at("weight").clone();  // not the module's own storage
  c.weights.at("weight").data<float>()[5] = NAN;
  std::string msg = error_of([&] { save_checkpoint(path("nan.h5"), c); });
  EXPECT_NE(msg.find(path("nan.h5") + ": not written: /weights/weight holds nan at element 5 of 12"), std::string::npos)
      << msg;
  EXPECT_FALSE(fs::exists(path("nan.h5")));
  for (const std::string counter : {"epoch", "step"}) {
    Checkpoint negative = sample_checkpoint(m);
    (counter == "epoch" ? negative.epoch : negative.step) = -5;
    save_checkpoint(path("m.h5"), negative);
    msg = error_of([&] { load_checkpoint(path("m.h5")); });
    EXPECT_NE(msg.find(fmt::format("{}: the root attribute '{}' holds -5, expected a count >= 0", path("m.h5"), counter)),
              std::string::npos) << msg;
  }
}

TEST_F(Checkpoints, TruncatedFilesFailCleanly) {
  Generator g(1);
  Linear m(30, 40, g);
  save_checkpoint(path("m.h5"), sample_checkpoint(m));
  auto size = fs::file_size(path("m.h5"));
  for (double keep : {0.1, 0.5, 0.9}) {
    fs::copy_file(path("m.h5"), path("cut.h5"), fs::copy_options::overwrite_existing);
    fs::resize_file(path("cut.h5"), static_cast<std::uintmax_t>(static_cast<double>(size) * keep));
    std::string msg = error_of([&] { load_checkpoint(path("cut.h5")); });
    EXPECT_NE(msg.find(path("cut.h5")), std::string::npos) << keep << ": " << msg;
  }
}

}  // namespace
}  // namespace mograd
