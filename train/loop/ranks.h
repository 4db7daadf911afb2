#pragma once
// The processes one job is spread over, as the training loop sees them: MPI ranks when
// `mpirun` started the program and it was built with MPI (train/dist/), else one rank, this
// process. The loop needs only an all-gather (every rank's bytes to every rank, in rank
// order) and the few agreements built on it below; everything MPI stays in train/dist/.
//
// Why an all-gather and not an all-reduce for gradients: MPI_Allreduce's order of summation
// is the implementation's, so its bits would depend on the rank count; gathering every
// chunk's gradient and summing them in chunk order on every rank gives the bits of one
// process running the same chunks (train/loop/data_parallel.h).
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace mograd {

class Ranks {
 public:
  virtual ~Ranks() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  bool is_root() const { return rank() == 0; }

  // Every rank passes its bytes (any length, ranks may differ); every rank gets all ranks'
  // bytes in rank order. `what` names the exchange in the error of one that never completes.
  virtual std::vector<std::vector<std::byte>> all_gather(std::span<const std::byte> mine, const std::string& what) = 0;

  // Waits until every rank calls it, for as long as that takes: for ranks that finish
  // independent work of any length (mograd repro's steps), where a deadline would fire on a
  // long training rather than a stuck rank. A rank that dies still ends the job (mpirun);
  // `while_waiting`, called about once a second while the others are awaited, may fail to
  // end the wait (mograd repro checks the others' heartbeats: train/loop/rank_heartbeat.h).
  virtual void wait_for_every_rank(const std::string& what, const std::function<void()>& while_waiting = {}) = 0;

  // How long a rank may go without answering before the others give up on it
  // (MOGRAD_MPI_TIMEOUT under MPI, train/dist/mpi_ranks.h).
  virtual double timeout_seconds() const { return 600.0; }

  // Ends every rank's process after an error on this one (MPI_Abort), so that none waits for
  // ever on a rank that is gone; nothing with one rank (the caller returns as usual).
  virtual void abort(int exit_code) = 0;
};

// The process's ranks: one unless set_ranks was given an MPI job's (train/dist/).
Ranks& ranks();
void set_ranks(std::unique_ptr<Ranks> r);

// Within its scope ranks() is this process alone: for work a rank does by itself in an MPI
// job (a step of `mograd repro` on one rank trains as one process would).
class AloneAmongRanks {
 public:
  AloneAmongRanks();
  ~AloneAmongRanks();
  AloneAmongRanks(const AloneAmongRanks&) = delete;
  AloneAmongRanks& operator=(const AloneAmongRanks&) = delete;

 private:
  std::unique_ptr<Ranks> job_;
};

// True when `flag` is true on any rank (a stop signal that reached one rank stops them all).
bool on_any_rank(bool flag, const std::string& what);
// Rank 0's `flag`, on every rank: for decisions taken from a clock (a time budget), which
// the ranks would not otherwise take at the same moment.
bool as_rank_0_says(bool flag, const std::string& what);
// Fails on every rank, naming `what` and the first rank whose `value` differs from rank 0's.
void require_same_on_every_rank(const std::string& value, const std::string& what);
// Fails unless this process is the only rank: for commands that do not run spread out.
void require_one_rank(const std::string& command);

}  // namespace mograd
