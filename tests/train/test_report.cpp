// The repro report (train/report/html_report.h) in both of its forms, and the step records
// `mograd repro --resume` decides by (train/cli/repro_steps.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <unistd.h>

#include "train/cli/repro_steps.h"
#include "train/report/html_report.h"

namespace mograd {
namespace {

report::HtmlReport a_report() {
  report::HtmlReport r("Title <1>");
  r.heading("Chapter 4");
  r.paragraph("a < b & c");
  r.table({"Table 4.1: MSE", {"method", "thesis: mse", "mse", "note"},
           {{"ours", "0.0035", "0.0031", "best"}, {"a|b", "-", "1e-05", ""}}});
  r.claims({{"ours beats every baseline", "0.0031 < 0.0040", true}, {"blinks regain depth", "TPR 0.2", false}});
  r.figure("Fig. 4.3", "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><line/></svg>");
  return r;
}

TEST(HtmlReport, EscapesTextAndInlinesTheFigureWithoutItsXmlDeclaration) {
  const std::string html = a_report().html();
  EXPECT_NE(html.find("<title>Title &lt;1&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<p>a &lt; b &amp; c</p>"), std::string::npos);
  EXPECT_NE(html.find("<caption>Table 4.1: MSE</caption>"), std::string::npos);
  EXPECT_NE(html.find("<td>a|b</td><td>-</td><td>1e-05</td><td></td>"), std::string::npos);
  EXPECT_NE(html.find("<span class=\"fails\">does not hold</span> blinks regain depth: TPR 0.2"), std::string::npos);
  EXPECT_NE(html.find("<figure>\n<svg xmlns"), std::string::npos);
  EXPECT_EQ(html.find("<?xml"), std::string::npos);
}

TEST(HtmlReport, MarkdownHoldsTheSameTablesAndClaimsAndNamesTheFigures) {
  const std::string md = a_report().markdown();
  EXPECT_EQ(md.rfind("# Title <1>\n", 0), 0u) << md;
  EXPECT_NE(md.find("\n## Chapter 4\n\na < b & c\n"), std::string::npos) << md;
  // Numbers right-aligned, text left; a '|' in a cell escaped.
  EXPECT_NE(md.find("**Table 4.1: MSE**\n\n| method | thesis: mse | mse | note |\n| --- | ---: | ---: | --- |\n"
                    "| ours | 0.0035 | 0.0031 | best |\n| a\\|b | - | 1e-05 |  |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- **holds** ours beats every baseline: 0.0031 < 0.0040\n"
                    "- **does not hold** blinks regain depth: TPR 0.2\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("*Figure (in report.html): Fig. 4.3*"), std::string::npos) << md;
  EXPECT_EQ(md.find("<svg"), std::string::npos);
}

TEST(ReproSteps, ARecordSaysFinishedOnlyOnceItHasItsSeconds) {
  const std::string path = (std::filesystem::temp_directory_path() / fmt::format("record_{}.step", ::getpid())).string();
  write_step_record(path, {"train cleaner --out m.h5", "mograd --threads 2 train cleaner --out m.h5", false, 0.0});
  StepRecord r = read_step_record(path);
  EXPECT_EQ(r.subcommand, "train cleaner --out m.h5");
  EXPECT_EQ(r.command, "mograd --threads 2 train cleaner --out m.h5");
  EXPECT_FALSE(r.finished);

  write_step_record(path, {"train cleaner --out m.h5", "mograd --threads 2 train cleaner --out m.h5", true, 61.25});
  r = read_step_record(path);
  EXPECT_TRUE(r.finished);
  EXPECT_DOUBLE_EQ(r.seconds, 61.25);

  std::ofstream(path) << "subcommand: train cleaner --out m.h5\nseconds: 12s\n";  // damaged: run it again
  EXPECT_FALSE(read_step_record(path).finished);
  std::filesystem::remove(path);
  EXPECT_FALSE(read_step_record(path).finished);  // missing
  EXPECT_EQ(read_step_record(path).subcommand, "");
}

}  // namespace
}  // namespace mograd
