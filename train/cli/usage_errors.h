#pragma once
// Usage errors (what CLI11's parser rejects) in the program's one error format: a single line
// `mograd: error: <subcommand>: <what was wrong>`, naming the subcommand the words reached, with
// "did you mean" for a misspelled subcommand or option, and the exit code kUsageError. --help
// is not an error: it prints and exits 0 as CLI11 does.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mograd {

// 2, as getopt-style tools use for a command line they cannot run; 1 is every other error.
inline constexpr int kUsageError = 2;

// The line to print for `e`, raised by app.parse on the words argv[1..argc) (without the
// "mograd: error: " prefix), or "" when `e` is a request for help that CLI11 answers itself.
std::string usage_error_message(CLI::App& app, const CLI::ParseError& e, const std::vector<std::string>& words);

// Of `candidates`, the one closest to `word` when it is close enough to be a slip of the
// keyboard (an edit distance of at most a third of the word, and at least 1), else "".
std::string closest_name(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace mograd
