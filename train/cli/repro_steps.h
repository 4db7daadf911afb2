#pragma once
// The steps of `mograd repro`, run one by one with one terminal line each, their times kept
// for the report, and — with --resume — a run that was stopped (a session's end, a reboot,
// Ctrl-C) picked up where it stood rather than started again: `--full` takes hours.
//
// Each step leaves two files in DIR/logs/, named by its number and subcommand:
//   NN_word.txt    everything the step printed (the evaluations' --json rows among it)
//   NN_word.step   its record: the subcommand line it ran and, once it finished, its seconds
// With resume, a step whose record names the same subcommand line and has its seconds is
// not run again: its log is read back, which is all the report needs (the trainings' models
// are written atomically before the record says finished). A training that was stopped
// part-way continues from its last checkpoint (the command's own --resume); any other
// unfinished step runs again from the start.
#include <filesystem>
#include <fmt/format.h>
#include <string>
#include <vector>

#include "tensor/parallel.h"
#include "tensor/storage_pool.h"
#include "train/cli/repro_invoke.h"
#include "train/loop/rank_heartbeat.h"
#include "train/loop/ranks.h"
#include "train/report/report_sections.h"

namespace mograd {

// What a step's record says.
struct StepRecord {
  std::string subcommand;  // "train cleaner --out …": what must match to reuse the step
  std::string command;     // the whole `mograd --threads N …` line, for the report
  bool finished = false;
  double seconds = 0.0;
};

// The record at `path`; an empty one when it is missing or unreadable (the step runs again).
StepRecord read_step_record(const std::string& path);
void write_step_record(const std::string& path, const StepRecord& record);

// How a StepRunner takes the steps. Under `mpirun` with several ranks (docs/distributed.md,
// "Work-parallel repro") every rank walks the steps in the `share` pass, each step run by the
// first rank to claim it (an exclusively created DIR/logs/NN_word.<run>.claim, so DIR must
// be one directory for every rank), a kind of step — the synthesis, the trainings, the rest —
// starting once every rank is done with the kinds before it; then rank 0 alone walks them
// again in the `gather` pass, which runs nothing that the share pass finished and makes the
// report from the steps' logs, as one process's run would have.
enum class StepPass { alone, share, gather };

class StepRunner {
 public:
  // `heartbeat` (share pass): told each step this rank takes, and checked while this rank
  // waits for the others, so that a rank that stopped answering stops the job.
  StepRunner(const std::filesystem::path& out, int steps, bool resume, report::ReproResults& results,
             StepPass pass = StepPass::alone, std::string run_id = "", RankHeartbeat* heartbeat = nullptr);

  // Runs `words` (the subcommand and its options, parsed by `add`, run by `runner`) under the
  // parent command `prefix` ("train", "eval" or ""), and returns what it printed. For a
  // training, `checkpoint` is the file whose existence means a stopped run can continue
  // (M.last.h5, or the regressor's M.runs folder); "" for the other steps.
  template <class Args, class Add, class Run>
  std::string run(const std::string& name, const std::string& prefix, std::vector<std::string> words, Add add,
                  Run runner, const std::string& checkpoint = "");

  // A step this run cannot take, said on its line.
  void skip(const std::string& name, const std::string& why);

 private:
  // The decision for the next step, before it runs; kGathered: the share pass ran it.
  enum class Plan { kRun, kContinue, kReuse, kGathered };
  struct Next {
    std::string log, record, subcommand, command;
    Plan plan = Plan::kRun;
    double seconds = 0.0;  // kReuse: the recorded time
  };
  Next plan_next(const std::string& prefix, const std::vector<std::string>& words, const std::string& checkpoint);
  void print_start(const std::string& name) const;
  void finish(const Next& next, const std::string& name, double seconds);  // its line and its report row
  // share pass: whether this rank takes the step (after waiting for the earlier kinds).
  bool claim(const std::string& prefix, const std::vector<std::string>& words, const Next& next);
  std::string claim_path(const std::vector<std::string>& words) const;
  [[noreturn]] void failed_on_this_rank(const std::string& name, const std::exception& e) const;

  std::filesystem::path logs_;
  int steps_;
  bool resume_;
  report::ReproResults& results_;
  StepPass pass_;
  std::string run_id_;
  RankHeartbeat* heartbeat_;
  int kind_ = 0;  // share pass: the kind of the last step (0 synthesis, 1 training, 2 the rest)
  int index_ = 0;
};

template <class Args, class Add, class Run>
std::string StepRunner::run(const std::string& name, const std::string& prefix, std::vector<std::string> words,
                            Add add, Run runner, const std::string& checkpoint) {
  const Next next = plan_next(prefix, words, checkpoint);
  if (pass_ == StepPass::share && !claim(prefix, words, next)) return {};
  if (heartbeat_) heartbeat_->doing(fmt::format("on step {} ({})", index_, name));
  print_start(name);
  if (next.plan == Plan::kReuse || next.plan == Plan::kGathered) {
    finish(next, name, next.seconds);
    return report::read_text_file(next.log);
  }
  if (next.plan == Plan::kRun) std::filesystem::remove(next.log);  // a fresh start, not after another run's lines
  if (next.plan == Plan::kContinue) words.push_back("--resume");
  write_step_record(next.record, {next.subcommand, next.command, false, 0.0});
  StepOutput o;
  try {
    // A rank's step trains as one process would, not with the job's other ranks.
    const AloneAmongRanks alone;
    o = invoke_subcommand<Args>(words, next.log, add, runner);
  } catch (const std::exception& e) {
    if (pass_ != StepPass::share) throw;
    failed_on_this_rank(name, e);
  }
  // The steps share one process, but not their tensors' sizes: each would leave its freed
  // blocks in the caching allocator for nobody (docs/results.md: 2.66 GiB at
  // the end of a --full run without this, against the largest step's own peak).
  storage_pool::empty_cache();
  write_step_record(next.record, {next.subcommand, next.command, true, o.seconds});
  finish(next, name, o.seconds);
  return o.text;
}

}  // namespace mograd
