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

}  // namespace
}  // namespace mograd
