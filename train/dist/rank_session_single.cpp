// The RankSession of a build without MPI: always one process (train/dist/rank_session.h).
#include "tensor/error.h"
#include "train/dist/launched_by_mpirun.h"
#include "train/dist/rank_session.h"

namespace mograd {

RankSession::RankSession(int& argc, char**& argv) : args_(argv, argv + argc) {}

RankSession::~RankSession() = default;

void RankSession::require_ranks_agree() const {
  if (const int n = ranks_launched_by_mpirun(); n > 1)
    fail("[mpi] mpirun started {} copies of this mograd, which was built without MPI: each would run alone and "
         "write the same files; install OpenMPI (libopenmpi-dev, `make deps`) and rebuild, or run one process",
         n);
}

}  // namespace mograd
