// The SVG line-plot library (train/eval/svg_plot.h) and `mograd plot` (train/cli/plot_command.h):
// well-formed output, round ticks covering the range, degenerate data, escaping, and the
// command's errors for unknown channels and sequences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "tests/support/test_support.h"
#include "train/cli/plot_command.h"
#include "train/data/dataset_io.h"
#include "train/eval/svg_plot.h"

namespace mograd {
namespace {

using test::error_of;
namespace fs = std::filesystem;

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

// A minimal XML checker for what render_svg emits: every start tag is closed in order
// (or self-closing), no stray '<' or '&' in text or attributes. Returns "" or the problem.
std::string xml_problem(const std::string& s) {
  std::vector<std::string> stack;
  std::size_t i = 0;
  auto check_entities = [&](std::size_t a, std::size_t b) -> std::string {
    for (std::size_t k = a; k < b; ++k)
      if (s[k] == '&') {
        const std::size_t semi = s.find(';', k);
        if (semi == std::string::npos || semi > b) return "bare & at " + std::to_string(k);
        const std::string ent = s.substr(k, semi - k + 1);
        if (ent != "&amp;" && ent != "&lt;" && ent != "&gt;" && ent != "&quot;" && ent != "&apos;") return "bad entity " + ent;
      }
    return "";
  };
  while (i < s.size()) {
    const std::size_t lt = s.find('<', i);
    const std::size_t end_text = lt == std::string::npos ? s.size() : lt;
    if (std::string e = check_entities(i, end_text); !e.empty()) return e;
    if (s.find('>', i) < end_text) return "stray > in text";
    if (lt == std::string::npos) break;
    const std::size_t gt = s.find('>', lt);
    if (gt == std::string::npos) return "unterminated tag";
    std::string tag = s.substr(lt + 1, gt - lt - 1);
    if (tag.find('<') != std::string::npos) return "< inside a tag: " + tag;
    if (std::string e = check_entities(lt, gt); !e.empty()) return e;
    i = gt + 1;
    if (tag.starts_with("?")) continue;
    if (tag.starts_with("/")) {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) return "unbalanced </" + name + ">";
      stack.pop_back();
      continue;
    }
    const bool self_closing = tag.ends_with("/");
    const std::string name = tag.substr(0, tag.find_first_of(" /\n"));
    if (!self_closing) stack.push_back(name);
  }
  if (!stack.empty()) return "unclosed <" + stack.back() + ">";
  return "";
}

// The `points` attribute of each polyline whose data-series is `name`, as point counts.
std::vector<int> polyline_points(const std::string& svg, const std::string& name) {
  std::vector<int> out;
  const std::string key = "<polyline data-series=\"" + name + "\"";
  for (std::size_t p = svg.find(key); p != std::string::npos; p = svg.find(key, p + 1)) {
    const std::size_t a = svg.find("points=\"", p) + 8, b = svg.find('"', a);
    std::istringstream in(svg.substr(a, b - a));
    std::string pt;
    int n = 0;
    while (in >> pt) ++n;
    out.push_back(n);
  }
  return out;
}

svg::Series ramp(const std::string& name, int n, double scale = 1.0) {
  svg::Series s;
  s.name = name;
  for (int i = 0; i < n; ++i) {
    s.x.push_back(i * 0.1);
    s.y.push_back(scale * std::sin(i * 0.3));
  }
  return s;
}

TEST(SvgPlot, WellFormedWithSeriesAndLegend) {
  svg::Figure fig;
  fig.title = "Figure <1> & friends";
  svg::Panel& a = fig.panels.emplace_back();
  a.title = "jawOpen";
  a.x_label = "time (s)";
  a.y_label = "weight";
  a.series.push_back(ramp("clean", 50));
  svg::Series noisy = ramp("noisy", 50, 1.1);
  noisy.style = svg::LineStyle::dashed;
  a.series.push_back(noisy);
  svg::Panel& b = fig.panels.emplace_back();
  b.series.push_back(ramp("a<b & c", 7));
  b.bands.push_back({0.0, 0.3, "sil", 0});
  b.bands.push_back({0.3, 0.6, "<p>", 1});
  const std::string s = svg::render_svg(fig);

  EXPECT_EQ(xml_problem(s), "");
  EXPECT_NE(s.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_EQ(s.find("http", s.find("xmlns") + 40), std::string::npos) << "nothing fetched from the network";
  EXPECT_EQ(polyline_points(s, "clean"), std::vector<int>{50});
  EXPECT_EQ(polyline_points(s, "noisy"), std::vector<int>{50});
  EXPECT_EQ(polyline_points(s, "a&lt;b &amp; c"), std::vector<int>{7});
  EXPECT_NE(s.find(">clean</text>"), std::string::npos);
  EXPECT_NE(s.find(">noisy</text>"), std::string::npos);
  EXPECT_NE(s.find(">a&lt;b &amp; c</text>"), std::string::npos);
  EXPECT_NE(s.find("Figure &lt;1&gt; &amp; friends"), std::string::npos);
  EXPECT_EQ(s.find("a<b"), std::string::npos);
  EXPECT_EQ(count(s, "stroke-dasharray=\"6 4\""), 2) << "the noisy polyline and its legend sample";
  EXPECT_EQ(count(s, "<g class=\"panel\">"), 2);
  EXPECT_NE(s.find(svg::palette()[0]), std::string::npos);
  EXPECT_NE(s.find(svg::palette()[1]), std::string::npos);
  EXPECT_EQ(s.find("nan"), std::string::npos);
  EXPECT_EQ(s.find("inf"), std::string::npos);
}

TEST(SvgPlot, EscapesText) {
  EXPECT_EQ(svg::escape_xml("a<b & \"c\" 'd' >"), "a&lt;b &amp; &quot;c&quot; &apos;d&apos; &gt;");
  EXPECT_EQ(svg::escape_xml(std::string("x\x01y")), "x y");
}

void expect_round_cover(double lo, double hi) {
  SCOPED_TRACE(::testing::Message() << "[" << lo << ", " << hi << "]");
  const std::vector<double> t = svg::nice_ticks(lo, hi);
  ASSERT_GE(t.size(), 2u);
  EXPECT_LE(t.size(), 12u);
  EXPECT_LE(t.front(), std::min(lo, hi));
  EXPECT_GE(t.back(), std::max(lo, hi));
  const double step = t[1] - t[0];
  ASSERT_GT(step, 0);
  // step is 1, 2 or 5 times a power of ten
  const double p = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double m = step / p;
  EXPECT_TRUE(std::abs(m - 1) < 1e-6 || std::abs(m - 2) < 1e-6 || std::abs(m - 5) < 1e-6 || std::abs(m - 10) < 1e-6) << step;
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(t[i] / step, std::round(t[i] / step), 1e-6) << "tick " << t[i] << " is a multiple of the step";
    if (i > 0) {
      EXPECT_NEAR(t[i] - t[i - 1], step, step * 1e-6);
    }
  }
  // Labels are short round numbers, without float noise like 0.30000000000000004
  for (double v : t) EXPECT_LE(svg::format_tick(v, step).size(), 9u) << svg::format_tick(v, step);
}

TEST(SvgPlot, TicksAreRoundAndCoverTheRange) {
  expect_round_cover(0.0, 1.0);
  expect_round_cover(0.03, 0.97);
  expect_round_cover(-0.13, 0.42);
  expect_round_cover(0.0, 12.37);
  expect_round_cover(3.2, 3.21);
  expect_round_cover(-1500, 98000);
  expect_round_cover(1e-5, 3e-5);
  expect_round_cover(5.0, 5.0);   // constant
  expect_round_cover(0.0, 0.0);
  expect_round_cover(2.0, -1.0);  // reversed
  EXPECT_EQ(svg::nice_ticks(0.0, 1.0), (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  const auto nan_ticks = svg::nice_ticks(std::nan(""), std::nan(""));
  EXPECT_EQ(nan_ticks.front(), 0.0);
  EXPECT_EQ(nan_ticks.back(), 1.0);
  EXPECT_EQ(svg::format_tick(0.30000000000000004, 0.1), "0.3");
  EXPECT_EQ(svg::format_tick(-1e-17, 0.2), "0");
  EXPECT_EQ(svg::format_tick(2500, 500), "2500");
  EXPECT_EQ(svg::format_tick(0.25, 0.05), "0.25");
}

TEST(SvgPlot, EmptyConstantAndNonFiniteSeries) {
  svg::Figure fig;
  svg::Panel& empty = fig.panels.emplace_back();
  empty.series.push_back({"nothing", {}, {}});
  svg::Panel& constant = fig.panels.emplace_back();
  constant.series.push_back({"flat", {0, 1, 2, 3}, {0.5, 0.5, 0.5, 0.5}});
  constant.series.push_back({"zero", {0, 1, 2, 3}, {0, 0, 0, 0}});
  svg::Panel& single = fig.panels.emplace_back();
  single.series.push_back({"one", {2.0}, {7.0}});
  svg::Panel& gaps = fig.panels.emplace_back();
  const double nan = std::nan(""), inf = INFINITY;
  gaps.series.push_back({"gappy", {0, 1, 2, 3, 4, 5, 6}, {1, 2, nan, 3, inf, 4, 5}});
  fig.panels.emplace_back();  // no series at all
  const std::string s = svg::render_svg(fig);
  EXPECT_EQ(xml_problem(s), "");
  EXPECT_EQ(s.find("nan"), std::string::npos);
  EXPECT_EQ(s.find("inf"), std::string::npos);
  EXPECT_TRUE(polyline_points(s, "nothing").empty());
  EXPECT_NE(s.find(">nothing</text>"), std::string::npos) << "an empty series keeps its legend entry";
  EXPECT_EQ(polyline_points(s, "flat"), std::vector<int>{4});
  EXPECT_EQ(polyline_points(s, "zero"), std::vector<int>{4});
  EXPECT_EQ(polyline_points(s, "one"), std::vector<int>{1});
  EXPECT_EQ(polyline_points(s, "gappy"), (std::vector<int>{2, 1, 2}));
  EXPECT_EQ(svg::render_svg(svg::Figure{}).find("nan"), std::string::npos);
  EXPECT_EQ(xml_problem(svg::render_svg(svg::Figure{})), "");
}

TEST(SvgPlot, FixedLimitsClampPoints) {
  svg::Figure fig;
  fig.width = 500;
  svg::Panel& p = fig.panels.emplace_back();
  p.y_min = 0.0;
  p.y_max = 1.0;
  p.series.push_back({"big", {0, 1}, {-5, 5}});
  const std::string s = svg::render_svg(fig);
  EXPECT_EQ(xml_problem(s), "");
  EXPECT_EQ(polyline_points(s, "big"), std::vector<int>{2});
  EXPECT_NE(s.find(">1.0</text>"), std::string::npos);
}

class Plot : public test::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    Dataset d;
    d.channels = {"jawOpen", "mouthClose", "eyeBlinkLeft"};
    for (int k = 0; k < 12; ++k) {
      Sequence a;
      a.id = "take" + std::to_string(k);
      a.subject = "s1";
      a.split = "train";
      a.fps = 30.0;
      const int n = 40;
      std::vector<double> t(n);
      for (int i = 0; i < n; ++i) t[i] = i / 30.0;
      a.time = Tensor::from(t, Shape{n}, Dtype::f64);
      a.clean = Tensor::empty(Shape{n, 3});
      if (k % 2 == 0) a.noisy = Tensor::empty(Shape{n, 3});
      for (int i = 0; i < n * 3; ++i) {
        a.clean.data<float>()[i] = 0.5f + 0.4f * std::sin(0.2f * static_cast<float>(i));
        if (a.noisy.defined()) a.noisy.data<float>()[i] = a.clean.data<float>()[i] + 0.05f * std::cos(1.7f * static_cast<float>(i));
      }
      if (k == 0)
        for (int i = 0; i < n; ++i) a.visemes.push_back(static_cast<std::int8_t>(i / 10));
      d.sequences.push_back(std::move(a));
    }
    file_ = path("data.h5");
    write_dataset(file_, d);
  }
  static std::string slurp(const std::string& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  std::string file_;
};

TEST_F(Plot, OnePanelPerChannelWithCleanAndNoisy) {
  PlotArgs args{file_, "take0", "JAWOPEN, eyeblinkleft", path("out.svg")};
  EXPECT_EQ(run_plot(args), 0);
  const std::string s = slurp(args.out);
  EXPECT_EQ(xml_problem(s), "");
  EXPECT_EQ(count(s, "<g class=\"panel\">"), 2);
  EXPECT_EQ(polyline_points(s, "clean"), (std::vector<int>{40, 40}));
  EXPECT_EQ(polyline_points(s, "noisy"), (std::vector<int>{40, 40}));
  EXPECT_NE(s.find(">jawOpen"), std::string::npos) << "the dataset's spelling of the channel";
  EXPECT_NE(s.find(">eyeBlinkLeft<"), std::string::npos);
  EXPECT_NE(s.find("time (s)"), std::string::npos);
  EXPECT_NE(s.find("<g class=\"bands\""), std::string::npos) << "visemes as a strip";
  EXPECT_EQ(s.find("nan"), std::string::npos);
  if (const char* keep = std::getenv("MOGRAD_PLOT_SVG_OUT")) fs::copy_file(args.out, keep, fs::copy_options::overwrite_existing);
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "temporary file left: " << e.path();

  // a sequence without a noisy track or visemes
  PlotArgs b{file_, "take1", "mouthClose", path("b.svg")};
  EXPECT_EQ(run_plot(b), 0);
  const std::string sb = slurp(b.out);
  EXPECT_EQ(polyline_points(sb, "clean"), std::vector<int>{40});
  EXPECT_TRUE(polyline_points(sb, "noisy").empty());
  EXPECT_EQ(sb.find("class=\"bands\""), std::string::npos);
}

TEST_F(Plot, UnknownChannelListsTheAvailableOnes) {
  const std::string e = error_of([&] { run_plot({file_, "take0", "jawOpen,mouthSmile", path("x.svg")}); });
  EXPECT_NE(e.find("no channel 'mouthSmile'"), std::string::npos) << e;
  EXPECT_NE(e.find("jawOpen, mouthClose, eyeBlinkLeft"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(path("x.svg")));
  const std::string empty = error_of([&] { run_plot({file_, "take0", " , ", path("x.svg")}); });
  EXPECT_NE(empty.find("--channels is empty"), std::string::npos) << empty;
}

TEST_F(Plot, UnknownSequenceListsAFewIds) {
  const std::string e = error_of([&] { run_plot({file_, "nope", "jawOpen", path("x.svg")}); });
  EXPECT_NE(e.find("no sequence 'nope'"), std::string::npos) << e;
  EXPECT_NE(e.find("take0"), std::string::npos) << e;
  EXPECT_NE(e.find("12 in all"), std::string::npos) << e;
  EXPECT_EQ(e.find("take9"), std::string::npos) << "only a few ids: " << e;
  EXPECT_FALSE(fs::exists(path("x.svg")));
}

TEST_F(Plot, UnwritableOutputIsAnError) {
  const std::string e = error_of([&] { run_plot({file_, "take0", "jawOpen", path("no/such/dir/x.svg")}); });
  EXPECT_NE(e.find("x.svg: the directory"), std::string::npos) << e;
}

TEST_F(Plot, CommandLineParses) {
  CLI::App app;
  PlotArgs args;
  add_plot_command(app, args);
  app.parse("plot f.h5 --seq s --channels a,b --out o.svg", false);
  EXPECT_EQ(args.file, "f.h5");
  EXPECT_EQ(args.seq, "s");
  EXPECT_EQ(args.channels, "a,b");
  EXPECT_EQ(args.out, "o.svg");
}

}  // namespace
}  // namespace mograd
