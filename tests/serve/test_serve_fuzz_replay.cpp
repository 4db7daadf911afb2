// fuzz_serve_request's inputs replayed the way the target runs them (tests/fuzz/replay_serve.h),
// as tests/train/test_fuzz_regressions.cpp replays the other targets': every seed of its
// corpus (tests/fuzz/corpus/serve_request/) must be parsed without a crash or a path out of
// the root, and every input in tests/fuzz/regressions/serve_request/ (one for each bug the
// fuzzer finds) must also give the piece of error its <input>.expected names ("(accepted)":
// none). Under scripts/test-sanitize the sanitizers watch the replay too.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/fuzz/replay_serve.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzz = fs::path(MOGRAD_FUZZ_DIR);

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The files of `dir` (none when it does not exist), without the .expected ones, in order.
std::vector<fs::path> inputs(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.path().extension() != ".expected") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FuzzRegressions, ServeRequest) {
  const std::vector<fs::path> seeds = inputs(kFuzz / "corpus" / "serve_request");
  ASSERT_FALSE(seeds.empty()) << "no seeds in " << (kFuzz / "corpus" / "serve_request");
  for (const fs::path& input : seeds) {
    SCOPED_TRACE(input.string());
    EXPECT_FALSE(fuzz::replay_serve_request(read_bytes(input)).escaped) << "a path out of the root was let through";
  }
  for (const fs::path& input : inputs(kFuzz / "regressions" / "serve_request")) {
    SCOPED_TRACE(input.string());
    fs::path expected_file = input;
    expected_file += ".expected";
    ASSERT_TRUE(fs::exists(expected_file)) << "no .expected file";
    const std::string first = read_bytes(expected_file), expected = first.substr(0, first.find('\n'));
    const fuzz::ServeReplay r = fuzz::replay_serve_request(read_bytes(input));
    EXPECT_FALSE(r.escaped) << "a path out of the root was let through";
    if (expected == "(accepted)")
      EXPECT_EQ(r.errors, "");
    else
      EXPECT_NE(r.errors.find(expected), std::string::npos) << "errors: " << (r.errors.empty() ? "(none)" : r.errors);
  }
}

}  // namespace
}  // namespace mograd
