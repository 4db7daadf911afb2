#pragma once
// The check every option naming a file to write carries (--out, --plot, --svg, …): the
// directory it goes in must exist. CLI11 runs it while parsing the command line, so a
// mistyped directory is an error at once, not after a training, a cleaning or an evaluation
// whose result could then not be written. "-" (standard output) passes.
#include <CLI/CLI.hpp>

namespace mograd {

const CLI::Validator& in_existing_directory();

}  // namespace mograd
