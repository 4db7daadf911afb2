#include "train/cli/result_record.h"

#include <fmt/format.h>

#include "train/cli/json.h"

namespace mograd {

ResultRecord::ResultRecord(std::string title) : title_(std::move(title)) {}

ResultRecord& ResultRecord::layout(int indent, int label_width) {
  indent_ = indent;
  width_ = label_width;
  return *this;
}

ResultRecord& ResultRecord::field(std::string key, std::string label, ResultTable::Cell value, std::string text, int digits) {
  if (text.empty()) text = ResultTable::text_of(value, digits);
  entries_.push_back({std::move(key), std::move(label), std::move(text), std::move(value), indent_, width_});
  return *this;
}

ResultRecord& ResultRecord::note(std::string text) {
  entries_.push_back({"", "", std::move(text), ResultTable::Absent{}, indent_, 0});
  return *this;
}

std::string ResultRecord::render(bool json) const {
  if (json) {
    JsonLine line;
    for (const Entry& e : entries_)
      if (!e.key.empty()) ResultTable::add_to(line, e.key, e.value);
    return line.str() + "\n";
  }
  std::string out = title_.empty() ? "" : title_ + "\n";
  for (const Entry& e : entries_) {
    if (e.key.empty() && e.label.empty()) {
      out += fmt::format("{:{}}{}\n", "", e.indent, e.text);
    } else if (!e.label.empty()) {
      out += fmt::format("{:{}}{:<{}} {}\n", "", e.indent, e.label, e.width, e.text);
    }
  }
  return out;
}

void ResultRecord::print(bool json) const { fmt::print("{}", render(json)); }

}  // namespace mograd
