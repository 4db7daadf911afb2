// A command's result table (train/cli/result_table.h): one set of rows, two renderings.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.h"
#include "train/cli/result_table.h"

namespace mograd {
namespace {

ResultTable sample() {
  ResultTable t("4.1", "Table 4.1  Smoothing",
                {{"method", ""}, {"", "method", -8}, {"thesis_mse", "thesis", 7, 3}, {"mse", "MSE", 8, 4}, {"frames", "frames", 6}});
  t.add({"raw", "Raw", 0.0173, 0.012345, 10LL});
  t.add({"ours", "Ours", NAN, std::monostate{}, 3LL});
  return t;
}

TEST(ResultTable, JsonHasTheKeyedColumnsInOrderWithNullForNothing) {
  EXPECT_EQ(sample().render(true),
            "{\"table\": \"4.1\", \"method\": \"raw\", \"thesis_mse\": 0.0173, \"mse\": 0.012345, \"frames\": 10}\n"
            "{\"table\": \"4.1\", \"method\": \"ours\", \"thesis_mse\": null, \"mse\": null, \"frames\": 3}\n");
}

TEST(ResultTable, TextHasTheHeadedColumnsAlignedWithDashForNothing) {
  EXPECT_EQ(sample().render(false),
            "\nTable 4.1  Smoothing\n"
            "  method    thesis      MSE frames\n"
            "  Raw        0.017   0.0123     10\n"
            "  Ours           -        -      3\n");
}

TEST(ResultTable, NegativeDigitsAreSignificantOnes) {
  ResultTable t("x", "X", {{"v", "v", 9, -4}});
  t.add({2.576e-05});
  t.add({41.961850835487795});
  EXPECT_EQ(t.render(false), "\nX\n          v\n  2.576e-05\n      41.96\n");
}

TEST(ResultTable, AnAbsentCellIsLeftOutOfItsJsonLineAndBlankInText) {
  ResultTable t("m", "Means", {{"method", "method", -6}, {"edits", "edits", 5}, {"mse", "MSE", 6, 3}});
  t.add({"a", ResultTable::Absent{}, 0.5});
  t.add({"mean", 2LL, ResultTable::Absent{}});
  EXPECT_EQ(t.render(true),
            "{\"table\": \"m\", \"method\": \"a\", \"mse\": 0.5}\n"
            "{\"table\": \"m\", \"method\": \"mean\", \"edits\": 2}\n");
  EXPECT_EQ(t.render(false),
            "\nMeans\n"
            "  method edits    MSE\n"
            "  a             0.500\n"
            "  mean       2\n");
}

TEST(ResultTable, TheIdKeyCanBeRenamedOrLeftOut) {
  ResultTable t = sample();
  t.id_key("stats");
  EXPECT_EQ(t.render(true).rfind("{\"stats\": \"4.1\", \"method\": \"raw\", ", 0), 0u);
  t.id_key("");
  EXPECT_EQ(t.render(true).rfind("{\"method\": \"raw\", \"thesis_mse\"", 0), 0u);
  EXPECT_EQ(t.render(false), sample().render(false));
}

// Rows printed as they come (a sweep's) are the same text and lines as the whole table.
TEST(ResultTable, TheHeadAndEachRowMakeTheWholeTable) {
  const ResultTable t = sample();
  for (bool json : {false, true})
    EXPECT_EQ(t.render_head(json) + t.render_row(0, json) + t.render_row(1, json), t.render(json)) << json;
  EXPECT_EQ(t.render_head(true), "");
}

// The claims' form: each row one line from the pattern, its headed cells in order.
TEST(ResultTable, ListedRowsFillThePatternWithTheirHeadedCells) {
  ResultTable t("claims", "Claims", {{"", "verdict"}, {"method", "claim"}, {"holds", ""}, {"detail", "detail"}});
  t.listed_as("  [{}] {}: {}");
  t.add({"holds", "a beats b", true, "0.1 vs 0.2"});
  t.add({"does not hold", "c", false, "-"});
  EXPECT_EQ(t.render(false), "\nClaims\n  [holds] a beats b: 0.1 vs 0.2\n  [does not hold] c: -\n");
  EXPECT_EQ(t.render(true),
            "{\"table\": \"claims\", \"method\": \"a beats b\", \"holds\": true, \"detail\": \"0.1 vs 0.2\"}\n"
            "{\"table\": \"claims\", \"method\": \"c\", \"holds\": false, \"detail\": \"-\"}\n");
}

TEST(ResultTable, ARowMustFillEveryColumn) {
  ResultTable t = sample();
  EXPECT_NE(test::error_of([&] { t.add({"x"}); }).find("a row of 1 cells, the table has 5 columns"), std::string::npos);
}

}  // namespace
}  // namespace mograd
