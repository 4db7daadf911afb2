#include "train/cli/repro_steps.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <unistd.h>

#include "tensor/error.h"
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

StepRunner::StepRunner(const fs::path& out, int steps, bool resume, report::ReproResults& results, StepPass pass,
                       std::string run_id, RankHeartbeat* heartbeat)
    : logs_(out / "logs"),
      steps_(steps),
      resume_(resume),
      results_(results),
      pass_(pass),
      run_id_(std::move(run_id)),
      heartbeat_(heartbeat) {
  fs::create_directories(logs_);
}

std::string StepRunner::claim_path(const std::vector<std::string>& words) const {
  return (logs_ / fmt::format("{:02d}_{}.{}.claim", index_, words.front(), run_id_)).string();
}

bool StepRunner::claim(const std::string& prefix, const std::vector<std::string>& words, const Next& next) {
  const int kind = words.front() == "synth" ? 0 : prefix == "train" ? 1 : 2;
  if (kind > kind_) {
    const std::string what = kind == 1 ? "the synthesis" : "the trainings";
    wait_for_every_rank(ranks(), what, heartbeat_);
    kind_ = kind;
  }
  const std::string path = claim_path(words);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return false;  // another rank has it
    fail("[repro] {}: cannot create the claim of step {} ({})", path, index_, std::strerror(errno));
  }
  // What the gather pass reports: a step an earlier run had finished says so.
  const std::string how = next.plan == Plan::kReuse ? "reused" : "ran";
  const bool written = ::write(fd, how.data(), how.size()) == static_cast<ssize_t>(how.size());
  ::close(fd);
  if (!written) fail("[repro] {}: cannot write the claim of step {}", path, index_);
  return true;
}

void StepRunner::failed_on_this_rank(const std::string& name, const std::exception& e) const {
  fail("[repro] step {} ({}) failed on rank {} of {}: {}; the steps that finished are kept, continue with the same "
       "command and --resume",
       index_, name, ranks().rank(), ranks().size(), e.what());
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
  const bool gathering = pass_ == StepPass::gather;
  const StepRecord before = resume_ || gathering ? read_step_record(next.record) : StepRecord{};
  if (gathering && before.subcommand == next.subcommand && before.finished) {
    next.plan = report::read_text_file(claim_path(words)) == "reused" ? Plan::kReuse : Plan::kGathered;
    next.seconds = before.seconds;
    if (!before.command.empty()) next.command = before.command;
    fs::remove(claim_path(words));
  } else if (before.subcommand == next.subcommand && before.finished) {
    next.plan = Plan::kReuse;
    next.seconds = before.seconds;
    if (!before.command.empty()) next.command = before.command;  // as it ran
  } else if (before.subcommand == next.subcommand && !checkpoint.empty() && fs::exists(checkpoint)) {
    next.plan = Plan::kContinue;  // its log keeps the part it ran before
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
