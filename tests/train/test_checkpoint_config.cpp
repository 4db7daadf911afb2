// Reading a checkpoint's config back (train/io/checkpoint_config.h): every model's loader
// goes through these, so each error must name the file, the key and what was expected.
#include <gtest/gtest.h>

#include <limits>

#include "tests/support/test_support.h"
#include "train/io/checkpoint_config.h"

namespace mograd {
namespace {

using test::error_of;

bool says(const std::string& error, const std::string& text) { return error.find(text) != std::string::npos; }

TEST(CheckpointConfig, IntegersAndRealsKeepToTheirRange) {
  const ConfigMap c{{"n", "7"}, {"big", "-3"}, {"p", "0.25"}, {"bad", "1e999"}};
  EXPECT_EQ(config_int(c, "n", "m.h5", 1, 8), 7);
  EXPECT_TRUE(says(error_of([&] { config_int(c, "n", "m.h5", 1, 6); }), "m.h5: config 'n' is '7', expected an integer in [1, 6]"));
  EXPECT_TRUE(says(error_of([&] { config_int(c, "big", "m.h5", 0, std::numeric_limits<std::int64_t>::max()); }),
                   "config 'big' is '-3', expected an integer ≥ 0"));
  EXPECT_DOUBLE_EQ(config_real(c, "p", "m.h5", 0, 1, "a probability"), 0.25);
  EXPECT_TRUE(says(error_of([&] { config_real(c, "bad", "m.h5", 0, 1e308, "a number"); }), "is '1e999', expected a number"));
  EXPECT_TRUE(says(error_of([&] { config_int(c, "gone", "m.h5", 0, 1); }), "m.h5: config has no 'gone'"));
}

TEST(CheckpointConfig, ListsSplitAndRefuseEmptyItems) {
  const ConfigMap c{{"names", "a,b,c"}, {"none", ""}, {"hole", "a,,b"}, {"pairs", "1:2"}};
  EXPECT_EQ(config_list(c, "names", "m.h5"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_TRUE(config_list(c, "none", "m.h5", true).empty());
  EXPECT_TRUE(says(error_of([&] { config_list(c, "none", "m.h5"); }), "config 'none' has an empty item"));
  EXPECT_TRUE(says(error_of([&] { config_list(c, "hole", "m.h5", true); }), "config 'hole' has an empty item in 'a,,b'"));
  EXPECT_EQ(split_config_items("1:2", ':', "pairs", "m.h5"), (std::vector<std::string>{"1", "2"}));
  EXPECT_TRUE(says(error_of([&] { split_config_items("1:", ':', "pairs", "m.h5"); }), "empty item in '1:'"));
}

TEST(CheckpointConfig, NumbersAndIndicesOfAList) {
  const ConfigMap c{{"x", "0.5,-2,1e3"}, {"i", "0,3"}, {"nan", "1,nan"}, {"empty", ""}};
  EXPECT_EQ(config_numbers(c, "x", "m.h5", 3), (std::vector<double>{0.5, -2, 1000}));
  EXPECT_TRUE(config_numbers(c, "empty", "m.h5").empty());
  EXPECT_TRUE(says(error_of([&] { config_numbers(c, "x", "m.h5", 2); }), "config 'x' has 3 values, expected 2"));
  EXPECT_TRUE(says(error_of([&] { config_numbers(c, "nan", "m.h5"); }), "config 'nan' is 'nan', expected finite numbers"));
  EXPECT_EQ(config_indices(c, "i", "m.h5", 4), (std::vector<std::int64_t>{0, 3}));
  EXPECT_TRUE(says(error_of([&] { config_indices(c, "i", "m.h5", 3); }), "config 'i' is '3', expected an integer in [0, 2]"));
}

}  // namespace
}  // namespace mograd
