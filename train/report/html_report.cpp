#include "train/report/html_report.h"

#include <cstdlib>
#include <fmt/format.h>

#include "train/eval/svg_plot.h"

namespace mograd::report {
namespace {

constexpr const char* kStyle = R"(
body { font-family: system-ui, sans-serif; max-width: 1000px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .5em 0 1.5em; font-size: .9em; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: .3em 0; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f3f3f3; }
ul.claims { list-style: none; padding-left: 0; }
.holds, .fails { font-weight: 600; padding: 0 .4em; border-radius: 3px; }
.holds { background: #d8f0d8; color: #175c17; } .fails { background: #f6d8d8; color: #7c1a1a; }
figure { margin: 1em 0; } figcaption { font-size: .9em; color: #555; }
figure svg { max-width: 100%; height: auto; }
)";

// A table cell or a line of text as Markdown shows it literally: a '|' would end the cell, and a
// line break would end the table.
std::string markdown_text(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

// Numbers read best right-aligned; a column of names or commands left-aligned.
bool numeric_column(const Table& t, std::size_t column) {
  for (const auto& row : t.rows) {
    if (column >= row.size() || row[column].empty() || row[column] == "-") continue;
    char* end = nullptr;
    std::strtod(row[column].c_str(), &end);
    if (*end != '\0') return false;
  }
  return true;
}

}  // namespace

std::string escape_html(const std::string& text) { return svg::escape_xml(text); }  // the same five characters

void HtmlReport::heading(const std::string& text, int level) {
  body_ += fmt::format("<h{0}>{1}</h{0}>\n", level, escape_html(text));
  markdown_ += fmt::format("\n{} {}\n\n", std::string(level, '#'), markdown_text(text));
}

void HtmlReport::paragraph(const std::string& text) {
  body_ += "<p>" + escape_html(text) + "</p>\n";
  markdown_ += markdown_text(text) + "\n\n";
}

void HtmlReport::table(const Table& t) {
  body_ += "<table>\n<caption>" + escape_html(t.caption) + "</caption>\n<tr>";
  for (const std::string& h : t.header) body_ += "<th>" + escape_html(h) + "</th>";
  body_ += "</tr>\n";
  for (const auto& row : t.rows) {
    body_ += "<tr>";
    for (const std::string& cell : row) body_ += "<td>" + escape_html(cell) + "</td>";
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";

  markdown_ += "**" + markdown_text(t.caption) + "**\n\n|";
  for (const std::string& h : t.header) markdown_ += fmt::format(" {} |", markdown_text(h));
  markdown_ += "\n|";
  for (std::size_t i = 0; i < t.header.size(); ++i) markdown_ += i > 0 && numeric_column(t, i) ? " ---: |" : " --- |";
  markdown_ += "\n";
  for (const auto& row : t.rows) {
    markdown_ += "|";
    for (const std::string& cell : row) markdown_ += fmt::format(" {} |", markdown_text(cell));
    markdown_ += "\n";
  }
  markdown_ += "\n";
}

void HtmlReport::claims(const std::vector<Claim>& claims) {
  body_ += "<ul class=\"claims\">\n";
  for (const Claim& c : claims)
    body_ += fmt::format("<li><span class=\"{}\">{}</span> {}: {}</li>\n", c.holds ? "holds" : "fails",
                         c.holds ? "holds" : "does not hold", escape_html(c.what), escape_html(c.detail));
  body_ += "</ul>\n";
  for (const Claim& c : claims)
    markdown_ += fmt::format("- **{}** {}: {}\n", c.holds ? "holds" : "does not hold", markdown_text(c.what),
                             markdown_text(c.detail));
  markdown_ += "\n";
}

void HtmlReport::figure(const std::string& caption, const std::string& svg_document) {
  const std::size_t start = svg_document.find("<svg");
  if (start == std::string::npos) return;  // not an SVG: nothing to show
  body_ += "<figure>\n" + svg_document.substr(start) + "\n<figcaption>" + escape_html(caption) +
           "</figcaption>\n</figure>\n";
  markdown_ += "*Figure (in report.html): " + markdown_text(caption) + "*\n\n";
}

std::string HtmlReport::html() const {
  return fmt::format("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{0}</title>\n"
                     "<style>{1}</style>\n</head>\n<body>\n<h1>{0}</h1>\n{2}</body>\n</html>\n",
                     escape_html(title_), kStyle, body_);
}

std::string HtmlReport::markdown() const { return "# " + markdown_text(title_) + "\n" + markdown_; }

}  // namespace mograd::report
