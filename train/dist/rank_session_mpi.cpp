// The RankSession of a build with MPI (train/dist/rank_session.h).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <mpi.h>
#include <thread>

#include "tensor/error.h"
#include "tensor/parallel.h"
#include "train/dist/launched_by_mpirun.h"
#include "train/dist/mpi_ranks.h"
#include "train/dist/rank_session.h"
#include "train/io/file_digest.h"

namespace mograd {
namespace {

// How many ranks of the job share this machine (its shared-memory domain).
int ranks_on_this_machine() {
  MPI_Comm local;
  if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &local) != MPI_SUCCESS) return 1;
  int n = 1;
  MPI_Comm_size(local, &n);
  MPI_Comm_free(&local);
  return n;
}

// The values of every --data option (`--data F` and `--data=F`).
std::vector<std::string> data_files(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--data" && i + 1 < args.size()) out.push_back(args[i + 1]);
    if (args[i].starts_with("--data=")) out.push_back(args[i].substr(7));
  }
  return out;
}

}  // namespace

RankSession::RankSession(int& argc, char**& argv) : args_(argv, argv + argc) {
  if (ranks_launched_by_mpirun() == 0) return;  // one process: MPI stays uninitialised
  int provided = 0;
  // Funneled: only the main thread calls MPI; OpenMP's threads compute between the calls.
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  auto r = std::make_unique<MpiRanks>();
  if (!r->is_root() && !std::freopen("/dev/null", "w", stdout)) std::fclose(stdout);
  // Two ranks on a 2-core machine each take one core, not both.
  if (!std::getenv("MOGRAD_THREADS"))
    set_num_threads(std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / ranks_on_this_machine()));
  set_ranks(std::move(r));
}

RankSession::~RankSession() {
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  if (initialised && !finalised) MPI_Finalize();
}

void RankSession::require_ranks_agree() const {
  if (ranks().size() == 1) return;
  require_same_on_every_rank(file_digest("/proc/self/exe"), "the mograd binary");
  require_same_on_every_rank(fmt::format("'{}'", fmt::join(args_.begin() + 1, args_.end(), " ")), "the command line");
  for (const std::string& data : data_files(args_))
    require_same_on_every_rank(file_digest(data), fmt::format("the dataset {}", data));
}

}  // namespace mograd
