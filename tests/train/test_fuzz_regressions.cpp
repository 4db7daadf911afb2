// Every input the fuzzers (tests/fuzz, scripts/fuzz-ci) ever found a bug with, replayed the
// way its target runs it (tests/fuzz/replay.h). Each lives in tests/fuzz/regressions/<target>/
// — the HDF5 file itself for the dataset and checkpoint targets (written from the finding with
// MOGRAD_FUZZ_KEEP, see tests/fuzz/fuzz_h5.h), the raw bytes for csv — beside
// <input>.expected: one line, a piece of the mograd::Error the input must now give (or
// "(accepted)" when it must be read without an error). Before its fix each input crashed,
// overflowed a buffer or allocated without bound; under scripts/test-sanitize the sanitizers
// watch the replay too.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/fuzz/replay.h"
#include "train/models/nonrecurrent.h"
#include <unistd.h>

namespace mograd {
namespace {

namespace fs = std::filesystem;

const fs::path kRegressions = fs::path(MOGRAD_TEST_DATA) / ".." / ".." / "fuzz" / "regressions";

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string first_line(const fs::path& p) {
  std::string text = read_bytes(p);
  return text.substr(0, text.find('\n'));
}

// The inputs of one target, with what each must give.
std::vector<std::pair<fs::path, std::string>> inputs(const std::string& target) {
  std::vector<std::pair<fs::path, std::string>> out;
  const fs::path dir = kRegressions / target;
  if (!fs::is_directory(dir)) return out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".expected") continue;
    fs::path expected = e.path();
    expected += ".expected";
    out.emplace_back(e.path(), fs::exists(expected) ? first_line(expected) : "(no .expected file)");
  }
  std::sort(out.begin(), out.end());
  return out;
}

void check(const std::string& target, const std::function<std::string(const fs::path&)>& replay) {
  for (const auto& [input, expected] : inputs(target)) {
    SCOPED_TRACE(input.string());
    ASSERT_NE(expected, "(no .expected file)");
    const std::string error = replay(input);
    if (expected == "(accepted)")
      EXPECT_EQ(error, "");
    else
      EXPECT_NE(error.find(expected), std::string::npos) << "error: " << (error.empty() ? "(none)" : error);
  }
}

TEST(FuzzRegressions, Dataset) {
  check("dataset", [](const fs::path& p) { return fuzz::replay_dataset(p.string()); });
}

TEST(FuzzRegressions, Checkpoint) {
  check("checkpoint", [](const fs::path& p) { return fuzz::replay_checkpoint(p.string()); });
}

TEST(FuzzRegressions, Csv) {
  check("csv", [](const fs::path& p) { return fuzz::replay_csv(read_bytes(p)); });
}

TEST(FuzzRegressions, Gbt) {
  check("gbt", [](const fs::path& p) { return fuzz::replay_gbt(read_bytes(p)); });
}

// The FC baseline's loader had the bug fuzz_checkpoint's huge_hidden_config.h5 shows for the
// cleaner (found by reading, not fuzzed: fuzz_checkpoint resumes a cleaner): a config of a
// billion hidden units with no weights behind it asked for 72 GB (std::bad_alloc, not a
// mograd::Error, or the OOM killer) before the weights were compared.
TEST(CheckpointLoaders, RefuseAnFcConfigLargerThanItsWeights) {
  const fs::path p = fs::temp_directory_path() / ("mograd_fc_config_" + std::to_string(::getpid()) + ".h5");
  Checkpoint c;
  c.model = "fc_baseline";
  c.config = {{"fc.channels", "2"}, {"fc.hidden", "1000000000"}, {"fc.hidden_layers", "1"},
              {"fc.order", std::to_string(kBaselineOrder)}, {"fc.alpha", "0.5"}};
  save_checkpoint(p.string(), c);
  const std::string error = fuzz::error_of([&] { (void)FcBaseline::load(p.string()); });
  fs::remove(p);
  EXPECT_NE(error.find("config declares an FC baseline of 1 x 1000000000 units"), std::string::npos) << error;
}

// The other way to declare a huge network: a trillion layers of one unit. Each layer's
// tensors are a few bytes, so a bound on tensor bytes alone would let the loader build
// millions of Linear modules (gigabytes of objects, minutes) before refusing; the bound
// charges every tensor its object's cost too (tensor/allocation_limit.h).
TEST(CheckpointLoaders, RefuseAnFcConfigOfATrillionTinyLayers) {
  const fs::path p = fs::temp_directory_path() / ("mograd_fc_layers_" + std::to_string(::getpid()) + ".h5");
  Checkpoint c;
  c.model = "fc_baseline";
  c.config = {{"fc.channels", "1"}, {"fc.hidden", "1"}, {"fc.hidden_layers", "1000000000000"},
              {"fc.order", std::to_string(kBaselineOrder)}, {"fc.alpha", "0.5"}};
  save_checkpoint(p.string(), c);
  const std::string error = fuzz::error_of([&] { (void)FcBaseline::load(p.string()); });
  fs::remove(p);
  EXPECT_NE(error.find("config declares an FC baseline of 1000000000000 x 1 units over 1 channels: building it needs"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace mograd
