#pragma once
// train/loop/ranks.h's Ranks over MPI_COMM_WORLD.
//
// No exchange of a training waits for ever: each all_gather is a non-blocking collective
// polled against a deadline, MOGRAD_MPI_TIMEOUT seconds (default 600) from its start, past
// which it fails naming the exchange, and main() aborts the job. A rank that dies is mpirun's to notice (it ends the
// job); the deadline catches the rank that lives but no longer answers (a stuck machine, a
// network gone) and the rank that left the loop early. The default is long because every
// rank waits at each exchange for the slowest: a machine half as fast as the others, or
// rank 0 writing a checkpoint, must not look dead. wait_for_every_rank, which mograd repro
// calls between kinds of step of any length, has no deadline of its own (ranks.h): its
// caller's check, run while it waits, is what gives up on a rank that stopped.
//
// Fault injection (tests only): MOGRAD_TEST_MPI_STALL=R:K makes rank R stop answering (sleep
// until killed) at its K-th exchange, so a test can see the others give up.
#include <mpi.h>

#include "train/loop/ranks.h"

namespace mograd {

class MpiRanks final : public Ranks {
 public:
  MpiRanks();  // MPI must be initialised
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::vector<std::vector<std::byte>> all_gather(std::span<const std::byte> mine, const std::string& what) override;
  void wait_for_every_rank(const std::string& what, const std::function<void()>& while_waiting) override;
  double timeout_seconds() const override { return timeout_seconds_; }
  [[noreturn]] void abort(int exit_code) override;

 private:
  // With a deadline (timeout_seconds_), or none and `while_waiting` called about once a second.
  void wait(MPI_Request& request, const std::string& what, bool deadline = true,
            const std::function<void()>& while_waiting = {});
  int rank_ = 0, size_ = 1;
  double timeout_seconds_;
  long exchanges_ = 0;
  long stall_at_ = 0;  // MOGRAD_TEST_MPI_STALL's K for this rank, 0 = never
};

}  // namespace mograd
