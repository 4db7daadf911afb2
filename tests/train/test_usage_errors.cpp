// Usage errors (train/cli/usage_errors.h): one line naming the subcommand the words reached,
// "did you mean" only for a slip of the keyboard, and --help left to CLI11.
#include <gtest/gtest.h>

#include "train/cli/usage_errors.h"

namespace mograd {
namespace {

// A parser shaped like the program's: global --threads, `train cleaner|regressor`, `info`.
struct Parser {
  CLI::App app{"test", "mograd"};
  std::string data, out;
  bool json = false;
  int threads = 0;
  Parser() {
    app.require_subcommand(1);
    app.fallthrough();
    app.add_option("--threads", threads);
    CLI::App* train = app.add_subcommand("train", "");
    train->require_subcommand(1);
    CLI::App* cleaner = train->add_subcommand("cleaner", "");
    cleaner->add_option("--data", data)->required();
    cleaner->add_option("--out", out);
    train->add_subcommand("regressor", "");
    app.add_subcommand("info", "")->add_flag("--json", json);
  }
  // The message for these words ("" if they parse, or ask for help).
  std::string error(std::vector<std::string> words) {
    std::vector<std::string> reversed(words.rbegin(), words.rend());
    try {
      app.parse(reversed);
    } catch (const CLI::ParseError& e) {
      return usage_error_message(app, e, words);
    }
    return "";
  }
};

TEST(UsageErrors, NameTheSubcommandAndSuggestOnlyNearNames) {
  EXPECT_EQ(Parser().error({"trian", "cleaner"}),
            "unknown subcommand 'trian' (did you mean train?); the subcommands are train or info");
  EXPECT_EQ(Parser().error({"train", "clener", "--data", "d.h5"}),
            "train: unknown subcommand 'clener' (did you mean cleaner?); the subcommands are cleaner or regressor");
  EXPECT_EQ(Parser().error({"train", "zzz"}), "train: unknown subcommand 'zzz'; the subcommands are cleaner or regressor");
  EXPECT_EQ(Parser().error({"train", "cleaner", "--data", "d.h5", "--dat", "x"}),
            "train cleaner: unknown option --dat (did you mean --data?)");
  EXPECT_EQ(Parser().error({"info", "--jsn"}), "info: unknown option --jsn (did you mean --json?)");
  EXPECT_EQ(Parser().error({"info", "--verbose"}), "info: unknown option --verbose");
  EXPECT_EQ(Parser().error({"train", "cleaner"}), "train cleaner: --data is required");
  // A misspelled required option is the slip, not the missing option it was meant to be;
  // a negative number, and an option's value, are no options.
  EXPECT_EQ(Parser().error({"train", "cleaner", "--dat", "d.h5"}), "train cleaner: unknown option --dat (did you mean --data?)");
  EXPECT_EQ(Parser().error({"train", "cleaner", "--out", "-1"}), "train cleaner: --data is required");
  EXPECT_EQ(Parser().error({"train", "cleaner", "--out", "--weird"}), "train cleaner: --data is required");
  EXPECT_EQ(Parser().error({"train"}), "train: a subcommand is needed: cleaner or regressor");
  EXPECT_EQ(Parser().error({}), "a subcommand is needed: train or info");
}

TEST(UsageErrors, GlobalOptionsMayFollowTheSubcommandAndHelpIsNoError) {
  Parser p;
  EXPECT_EQ(p.error({"train", "cleaner", "--data", "d.h5", "--threads", "3"}), "");
  EXPECT_EQ(p.threads, 3);
  EXPECT_EQ(p.data, "d.h5");
  // An option's value is not taken for a subcommand: "1" is --threads's, "info" the subcommand.
  EXPECT_EQ(Parser().error({"--threads", "1", "info", "--jsn"}), "info: unknown option --jsn (did you mean --json?)");
  EXPECT_EQ(Parser().error({"info", "--help"}), "");
}

TEST(UsageErrors, ClosestNameIsASlipOrNothing) {
  const std::vector<std::string> names{"cleaner", "regressor", "inpaint"};
  EXPECT_EQ(closest_name("cleanr", names), "cleaner");
  EXPECT_EQ(closest_name("regresor", names), "regressor");
  EXPECT_EQ(closest_name("inpiant", names), "inpaint");  // two letters swapped: one slip
  EXPECT_EQ(closest_name("clean", names), "");           // two letters short of "cleaner"
  EXPECT_EQ(closest_name("x", names), "");
}

}  // namespace
}  // namespace mograd
