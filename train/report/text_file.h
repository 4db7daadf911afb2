#pragma once
// Whole files as text, for the report: the SVG figures the evaluations wrote, the steps' logs.
#include <string>

namespace mograd::report {

// A whole file's bytes; "" when it cannot be read (a step that wrote nothing yet).
std::string read_text_file(const std::string& path);

// Writes `text` to `path` atomically (a temporary file beside it, renamed over it), so a
// reader never sees half a report; fails naming the file.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace mograd::report
