#pragma once
// Whole files read as text, for the report: the SVG figures the evaluations wrote, the steps'
// logs. (The report itself is written with train/io/text_file.h's write_text_atomically.)
#include <string>

namespace mograd::report {

// A whole file's bytes; "" when it cannot be read (a step that wrote nothing yet).
std::string read_text_file(const std::string& path);

}  // namespace mograd::report
