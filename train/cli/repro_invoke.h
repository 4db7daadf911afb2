#pragma once
// How `mograd repro` runs a step: one of mograd's own subcommands, in this process, exactly
// as its command line would (CLI11 parses the words into that command's own arguments, with
// the same defaults and checks), its standard output going to a log file — so the repro
// reuses every command's training, tables and claims instead of re-implementing them, and
// the terminal keeps one line per step.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "train/report/text_file.h"

namespace mograd {

// What one step printed (its whole standard output) and how long it took.
struct StepOutput {
  std::string text;
  double seconds = 0.0;
};

// Runs `run(args)` with standard output appended to `log_path`, after parsing `words`
// (the subcommand's name first, then its options) with the parser `add(app, args)`
// registers. A non-zero exit or a parse error is an error naming the step and its log.
template <class Args, class Add, class Run>
StepOutput invoke_subcommand(const std::vector<std::string>& words, const std::string& log_path, Add add, Run run);

// The plumbing behind invoke_subcommand, not templated.
class StdoutToFile {
 public:
  explicit StdoutToFile(const std::string& path);  // from here on, stdout goes to the file
  ~StdoutToFile();                                  // restores the terminal
  StdoutToFile(const StdoutToFile&) = delete;
  StdoutToFile& operator=(const StdoutToFile&) = delete;

 private:
  int saved_fd_ = -1;
};
double seconds_since(double start);  // steady clock, seconds
double steady_seconds();
void parse_words(CLI::App& app, const std::vector<std::string>& words, const std::string& log_path);
std::string joined_words(const std::vector<std::string>& words);
[[noreturn]] void step_failed(const std::vector<std::string>& words, const std::string& log_path, const std::string& why);

template <class Args, class Add, class Run>
StepOutput invoke_subcommand(const std::vector<std::string>& words, const std::string& log_path, Add add, Run run) {
  CLI::App app{"mograd", "mograd"};
  Args args;
  add(app, args);
  parse_words(app, words, log_path);
  const double start = steady_seconds();
  const std::size_t before = report::read_text_file(log_path).size();
  int status = 0;
  try {
    StdoutToFile redirect(log_path);
    status = run(args);
  } catch (const std::exception& e) {
    step_failed(words, log_path, e.what());
  }
  if (status != 0) step_failed(words, log_path, "exit status " + std::to_string(status));
  StepOutput out;
  out.seconds = seconds_since(start);
  out.text = report::read_text_file(log_path).substr(before);
  return out;
}

}  // namespace mograd
