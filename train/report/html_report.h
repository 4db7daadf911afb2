#pragma once
// A self-contained HTML report: headings, paragraphs, tables, claims and inline SVG figures
// in one file with its CSS inline — no script, no font, nothing fetched, so it opens from
// disk in any browser and renders the same headless. The same content is kept as Markdown
// too (report.md: the headings, text, tables and claims, each figure by its caption), which
// a terminal shows as it is and a README can quote, so no number is copied by hand.
#include <string>
#include <vector>

namespace mograd::report {

struct Table {
  std::string caption;                        // shown above the table; names the thesis table
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // cells as text (escaped when written)
};

struct Claim {
  std::string what, detail;
  bool holds = false;
};

class HtmlReport {
 public:
  explicit HtmlReport(std::string title) : title_(std::move(title)) {}
  void heading(const std::string& text, int level = 2);
  void paragraph(const std::string& text);
  void table(const Table& t);
  void claims(const std::vector<Claim>& claims);
  // An SVG document (as svg::render_svg or a file written by an evaluation holds it),
  // inlined under its caption; an XML declaration or doctype before <svg is dropped.
  void figure(const std::string& caption, const std::string& svg_document);
  std::string html() const;
  std::string markdown() const;

 private:
  std::string title_, body_, markdown_;
};

std::string escape_html(const std::string& text);

}  // namespace mograd::report
