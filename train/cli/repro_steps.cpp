#include "train/cli/repro_steps.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "train/io/text_file.h"
#include "train/report/text_file.h"

namespace mograd {
namespace fs = std::filesystem;

StepRecord read_step_record(const std::string& path) {
  StepRecord r;
  std::istringstream in(report::read_text_file(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.starts_with("subcommand: ")) r.subcommand = line.substr(12);
    if (line.starts_with("command: ")) r.command = line.substr(9);
    if (line.starts_with("seconds: ")) {
      char* end = nullptr;
      r.seconds = std::strtod(line.c_str() + 9, &end);
      r.finished = end != line.c_str() + 9 && *end == '\0' && r.seconds >= 0;
    }
  }
  return r;
}

void write_step_record(const std::string& path, const StepRecord& record) {
  std::string text = "subcommand: " + record.subcommand + "\ncommand: " + record.command + "\n";
  if (record.finished) text += fmt::format("seconds: {:.3f}\n", record.seconds);
  write_text_atomically(path, text);
}

StepRunner::StepRunner(const fs::path& out, int steps, bool resume, report::ReproResults& results)
    : logs_(out / "logs"), steps_(steps), resume_(resume), results_(results) {
  fs::create_directories(logs_);
}

StepRunner::Next StepRunner::plan_next(const std::string& prefix, const std::vector<std::string>& words,
                                       const std::string& checkpoint) {
  ++index_;
  Next next;
  const fs::path stem = logs_ / fmt::format("{:02d}_{}", index_, words.front());
  next.log = stem.string() + ".txt";
  next.record = stem.string() + ".step";
  next.subcommand = (prefix.empty() ? "" : prefix + " ") + joined_words(words);
  next.command = fmt::format("mograd --threads {} {}", num_threads(), next.subcommand);
  const StepRecord before = resume_ ? read_step_record(next.record) : StepRecord{};
  if (before.subcommand == next.subcommand && before.finished) {
    next.plan = Plan::kReuse;
    next.seconds = before.seconds;
    if (!before.command.empty()) next.command = before.command;  // as it ran
  } else if (before.subcommand == next.subcommand && !checkpoint.empty() && fs::exists(checkpoint)) {
    next.plan = Plan::kContinue;  // its log keeps the part it ran before
  } else {
    fs::remove(next.log);
  }
  return next;
}

void StepRunner::print_start(const std::string& name) const {
  fmt::print("[repro {:2d}/{}] {:<48} ", index_, steps_, name);
  std::fflush(stdout);
}

void StepRunner::finish(const Next& next, const std::string& name, double seconds) {
  const char* how = next.plan == Plan::kReuse      ? "finished by an earlier run; not run again"
                    : next.plan == Plan::kContinue ? "continued from its last checkpoint; the time is this run's part"
                                                   : "";
  fmt::print("{:7.1f} s   (log: {}){}{}\n", seconds, next.log, *how ? "; " : "", how);
  std::fflush(stdout);
  results_.steps.push_back({name, next.command, seconds, how});
}

void StepRunner::skip(const std::string& name, const std::string& why) {
  fmt::print("[repro {:2d}/{}] {:<48} skipped: {}\n", ++index_, steps_, name, why);
  std::fflush(stdout);
}

}  // namespace mograd
