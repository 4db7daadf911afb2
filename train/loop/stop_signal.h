#pragma once
// SIGINT (Ctrl-C) and SIGTERM during a training. The first one asks the run to stop at the
// next safe point: the batch running finishes, the epoch ends there (validated, saved as
// <out>.h5 / <out>.last.h5 like any other, its log row written), and the program exits
// with 128 + the signal's number (130 for SIGINT, 143 for SIGTERM, the shell's convention
// for a job a signal ended), so scripts see the training did not finish. `--resume`
// continues after that epoch. A second signal ends the process at once (the default
// action): checkpoint writes are atomic, so that loses the epoch, never a file.
//
// A TrainingRun holds a StopSignals while it runs; the handlers are the process's previous
// ones again once it ends, so Ctrl-C outside a training behaves as usual.
#include "tensor/error.h"

namespace mograd {

class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  // 0, or the signal that asked to stop (SIGINT or SIGTERM).
  static int requested();
};

// Thrown once the interrupted run has saved; main() prints it and exits with exit_code().
class Interrupted : public Error {
 public:
  Interrupted(int signal, const std::string& what) : Error(what), signal_(signal) {}
  int exit_code() const { return 128 + signal_; }

 private:
  int signal_;
};

// "SIGINT", "SIGTERM"
const char* signal_name(int signal);

}  // namespace mograd
