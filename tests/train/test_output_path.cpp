// The command-line checks of outputs (train/cli/output_path.h): an output option naming the
// same file as an input option (by path, symbolic or hard link, or through a side file) is
// refused while parsing, before any command runs; distinct files and "-" pass.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>

#include "tests/support/test_support.h"
#include "train/cli/output_path.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

class OutputPath : public test::TempDirTest {
 protected:
  // The parse error of `--in IN --out OUT` for a command whose --out has the side file
  // <out>.side, "" when it parses.
  std::string parse_error(const std::string& in, const std::string& out) {
    CLI::App app;
    std::string a, b;
    app.add_option("--in", a);
    app.add_option("--out", b)->check(in_existing_directory());
    refuse_outputs_over_inputs(&app, {{"--out", [](const std::string& o) { return std::vector<std::string>{o + ".side"}; }}},
                               {"--in"});
    std::vector<std::string> args = {"--out", out, "--in", in};
    std::reverse(args.begin(), args.end());
    try {
      app.parse(args);
    } catch (const CLI::ParseError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(OutputPath, AnOutputNamingTheInputIsRefusedByPathAndLink) {
  std::ofstream(path("in.csv")) << "x\n";
  fs::create_symlink("in.csv", path("soft.csv"));
  fs::create_hard_link(path("in.csv"), path("hard.csv"));
  for (const char* out : {"in.csv", "soft.csv", "hard.csv"}) {
    const std::string e = parse_error(path("in.csv"), path(out));
    EXPECT_NE(e.find(fmt::format("--out {} is the same file as --in {}: writing it would destroy the input", path(out),
                                 path("in.csv"))),
              std::string::npos)
        << e;
  }
}

TEST_F(OutputPath, ASideFileNamingTheInputIsRefused) {
  std::ofstream(path("m.side")) << "x\n";
  const std::string e = parse_error(path("m.side"), path("m"));
  EXPECT_NE(e.find("--out " + path("m") + "'s side file " + path("m.side") + " is the same file as --in"), std::string::npos) << e;
}

TEST_F(OutputPath, DistinctFilesAndStandardOutputPass) {
  std::ofstream(path("in.csv")) << "x\n";
  EXPECT_EQ(parse_error(path("in.csv"), path("out.csv")), "");
  EXPECT_EQ(parse_error(path("in.csv"), "-"), "");
  EXPECT_EQ(parse_error("-", "-"), "");
}

TEST_F(OutputPath, ADirectoryAsOutputIsRefusedWhileParsing) {
  fs::create_directories(path("dir"));
  EXPECT_NE(parse_error(path("in.csv"), path("dir")).find("is a directory"), std::string::npos);
}

}  // namespace
}  // namespace mograd
