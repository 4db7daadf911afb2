// Determinism (issue 10, item 6): the same seed gives bit-identical checkpoints — every
// weight and buffer, the optimizer's state, the generator's state, the step and epoch — for
// every model mograd trains: the ch. 4 cleaner, ch. 5's regressor + autoencoder stages and the
// Holden baseline's, ch. 6's GAN. And not only at the same thread count: 1 and 2 threads
// give the same bits too, because no kernel's result depends on how its work is split (see
// tensor/parallel.h's rule; docs/reliability.md, "Determinism").
//
// Tiny models and one or two epochs: what is checked is the bits, not the learning. Every
// checkpoint a training writes (best and last, each stage's) is compared; the config only
// differs in the wall times it records (run.seconds, train.seconds, each stage's seconds), which are left out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "tensor/parallel.h"
#include "tests/support/synthetic_corpus.h"
#include "tests/support/test_support.h"
#include "train/face/simulator.h"
#include "train/io/checkpoint.h"
#include "train/models/cleaner_training.h"
#include "train/models/inpaint_training.h"
#include "train/models/regressor_training.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

// The same bytes: a tolerance, or even ==, would let -0 and +0 (or two NaNs) pass.
bool same_bits(const Tensor& a, const Tensor& b) {
  return a.dtype() == b.dtype() && a.shape() == b.shape() && std::memcmp(a.raw(), b.raw(), a.nbytes()) == 0;
}

void expect_same_state(const StateDict& a, const StateDict& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (const auto& [name, t] : a) {
    auto it = b.find(name);
    ASSERT_NE(it, b.end()) << what << ": " << name;
    EXPECT_TRUE(same_bits(t, it->second)) << what << ": " << name << " differs";
  }
}

// Every checkpoint (*.h5) under dir, relative to it, sorted.
std::vector<std::string> checkpoints_in(const fs::path& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".h5") files.push_back(fs::relative(e.path(), dir).string());
  std::sort(files.begin(), files.end());
  return files;
}

// The two folders hold the same checkpoints, bit for bit.
void expect_same_checkpoints(const fs::path& a, const fs::path& b) {
  const std::vector<std::string> files = checkpoints_in(a);
  ASSERT_FALSE(files.empty()) << a;
  ASSERT_EQ(files, checkpoints_in(b));
  for (const std::string& f : files) {
    const Checkpoint x = load_checkpoint((a / f).string()), y = load_checkpoint((b / f).string());
    EXPECT_EQ(x.model, y.model) << f;
    EXPECT_EQ(x.step, y.step) << f;
    EXPECT_EQ(x.epoch, y.epoch) << f;
    auto config = [](std::map<std::string, std::string> c) {
      c.erase("run.seconds");  // wall times
      c.erase("train.seconds");
      for (auto& [key, value] : c)  // "stage.<group>.<stage>": "best val V at epoch E of N, S s"
        if (key.starts_with("stage.") && value.ends_with(" s")) value.erase(value.rfind(", "));
      return c;
    };
    const auto cx = config(x.config), cy = config(y.config);
    EXPECT_EQ(cx.size(), cy.size()) << f;
    for (const auto& [key, value] : cx) {
      auto it = cy.find(key);
      EXPECT_TRUE(it != cy.end() && it->second == value) << f << " config " << key << ": " << value << " vs "
                                                          << (it == cy.end() ? "(missing)" : it->second);
    }
    expect_same_state(x.weights, y.weights, f + " weights");
    expect_same_state(x.optimizer, y.optimizer, f + " optimizer");
    ASSERT_EQ(x.rng.has_value(), y.rng.has_value()) << f;
    if (x.rng) {
      EXPECT_EQ(0, std::memcmp(x.rng->words, y.rng->words, sizeof x.rng->words)) << f << " generator";
      EXPECT_EQ(x.rng->has_spare, y.rng->has_spare) << f;
      if (x.rng->has_spare) {
        EXPECT_EQ(0, std::memcmp(&x.rng->spare_normal, &y.rng->spare_normal, sizeof(double))) << f;
      }
    }
  }
}

class Determinism : public test::TempDirTest {
 protected:
  void TearDown() override {
    set_num_threads(1);
    test::TempDirTest::TearDown();
  }
  // Runs train(out) at `threads` threads into a folder of its own; returns the folder.
  fs::path run(const std::string& name, int threads, const std::function<void(const std::string& out)>& train) {
    const fs::path d = dir_ / name;
    fs::create_directories(d);
    set_num_threads(threads);
    train((d / "m.h5").string());
    return d;
  }
  // Two runs at 2 threads and one at 1: all three the same bits.
  void expect_deterministic(const std::function<void(const std::string& out)>& train) {
    const fs::path a = run("a", 2, train), b = run("b", 2, train), one = run("one", 1, train);
    {
      SCOPED_TRACE("same seed, 2 threads twice");
      expect_same_checkpoints(a, b);
    }
    {
      SCOPED_TRACE("same seed, 1 thread and 2 threads");
      expect_same_checkpoints(a, one);
    }
  }
};

Dataset performance_corpus() {
  return test::simulated_corpus(4, 2, [&](int s, int take, synth::SequenceSpec& spec) {
    const char* splits[] = {"train", "train", "val", "test"};
    spec.id = "s" + std::to_string(s) + "_" + std::to_string(take);
    spec.subject = "subject" + std::to_string(s);
    spec.split = splits[s];
    spec.group = "performance";
    spec.fps = 30.0;
    spec.sentences = 0;
    spec.frames = 360;
    spec.store_visemes = false;
  });
}

Dataset speakers() {
  return test::simulated_corpus(3, 2, [&](int s, int k, synth::SequenceSpec& spec) {
    spec.id = "s" + std::to_string(s) + "_" + std::to_string(k);
    spec.subject = "s" + std::to_string(s);
    spec.split = s == 2 ? "test" : "train";
    spec.sentences = 1;
    spec.noisy = false;
  });
}

TEST_F(Determinism, CleanerCheckpointsAreTheSameBitsAtOneAndTwoThreads) {
  const Dataset ds = performance_corpus();
  const CleanerConfig config{.channels = ds.channels, .layers = 2, .hidden = 16};
  expect_deterministic([&](const std::string& out) {
    CleanerTrainOptions o;
    o.run.out = out;
    o.run.epochs = 2;
    o.run.quiet = true;
    o.batch = 8;
    train_cleaner(ds, "performance", config, o);
  });
}

RegressorTrainOptions small_editing(const Dataset& ds, EditingArchitecture system) {
  RegressorTrainOptions o;
  o.architecture.system = system;
  o.architecture.widths = {8, 16};
  o.architecture.holden.hidden = 16;
  o.batch = 16;
  o.epochs = 2;
  o.patience = 0;
  o.heldout = test_subjects(ds, "speech");
  o.quiet = true;
  return o;
}

// Ours: both stages (the U-Net regressor, then the autoencoder after it) of every face group.
TEST_F(Determinism, RegressorAndAutoencoderCheckpointsAreTheSameBitsAtOneAndTwoThreads) {
  const Dataset ds = speakers();
  expect_deterministic([&](const std::string& out) {
    RegressorTrainOptions o = small_editing(ds, EditingArchitecture::ours);
    o.out = out;
    train_editing_system(ds, o);
  });
}

TEST_F(Determinism, HoldenCheckpointsAreTheSameBitsAtOneAndTwoThreads) {
  const Dataset ds = speakers();
  expect_deterministic([&](const std::string& out) {
    RegressorTrainOptions o = small_editing(ds, EditingArchitecture::holden);
    o.out = out;
    train_editing_system(ds, o);
  });
}

TEST_F(Determinism, GanCheckpointsAreTheSameBitsAtOneAndTwoThreads) {
  const Dataset ds = synth::synthesize_preset("demo", 1);
  const InpaintConfig config{.channels = ds.channels, .frames = 48, .hidden = 16};
  expect_deterministic([&](const std::string& out) {
    InpaintTrainOptions o;
    o.batch = 8;
    o.max_batches_per_epoch = 6;
    o.run.out = out;
    o.run.epochs = 2;
    o.run.quiet = true;
    train_inpaint(ds, config, o);
  });
}

}  // namespace
}  // namespace mograd
