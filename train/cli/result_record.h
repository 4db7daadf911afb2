#pragma once
// A command's result that is one record rather than rows (a dataset's summary, the CPU a build
// runs on, a corpus's statistics), printed from the same values as one JSON line (`--json`)
// or as aligned "label  value" lines for people. Each field is declared once, with its JSON key
// and its text label, so the two renderings cannot drift apart; ResultTable is its many-row
// counterpart and shares its cells.
#include <string>
#include <vector>

#include "train/cli/result_table.h"

namespace mograd {

class ResultRecord {
 public:
  // `title`: the text's first line (none if empty). Labels are indented by 2 and padded to 10
  // until layout() says otherwise.
  explicit ResultRecord(std::string title = {});

  // The indent and label width of the text lines of the fields that follow.
  ResultRecord& layout(int indent, int label_width);
  // A field: its JSON key (empty: text only), its text label (empty: JSON only), its value,
  // and how the text shows it (empty: as a table cell shows the value, with `digits`).
  ResultRecord& field(std::string key, std::string label, ResultTable::Cell value, std::string text = {}, int digits = 5);
  // A line of the text alone, at the current indent (a heading inside the record).
  ResultRecord& note(std::string text);

  std::string render(bool json) const;
  void print(bool json) const;

 private:
  struct Entry {
    std::string key, label, text;
    ResultTable::Cell value;
    int indent = 2, width = 10;
  };
  std::string title_;
  int indent_ = 2, width_ = 10;
  std::vector<Entry> entries_;
};

}  // namespace mograd
