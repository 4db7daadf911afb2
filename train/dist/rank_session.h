#pragma once
// The `mograd` program's membership of an MPI job, for main() to hold for its whole run.
//
// Built with MPI (CMake found it; rank_session_mpi.cpp) and started by `mpirun`, the
// session joins the job: train/loop/ranks.h's ranks() become the job's ranks, the ranks
// other than 0 send their standard output to /dev/null (rank 0 alone logs; errors still
// reach standard error), and each rank takes its share of the machine's cores unless
// MOGRAD_THREADS or --threads say otherwise. Without MPI (rank_session_single.cpp) the
// program is one process, and refuses to run as one of several that `mpirun` started.
// Started without `mpirun`, both are one process and MPI is never initialised.
#include <vector>
#include <string>

namespace mograd {

class RankSession {
 public:
  RankSession(int& argc, char**& argv);
  ~RankSession();  // leaves the job (MPI_Finalize) after a run that ended normally
  RankSession(const RankSession&) = delete;
  RankSession& operator=(const RankSession&) = delete;

  // Refuses, on every rank, a job whose ranks differ in the mograd binary, the command line
  // or the contents of a --data file (named in the message), before any work is done.
  void require_ranks_agree() const;

 private:
  std::vector<std::string> args_;
};

}  // namespace mograd
