#include "train/dist/mpi_ranks.h"

#include <chrono>
#include <climits>
#include <cstdlib>
#include <string>
#include <thread>

#include "tensor/error.h"

namespace mograd {
namespace {

double timeout_from_environment() {
  const char* env = std::getenv("MOGRAD_MPI_TIMEOUT");
  if (!env || !*env) return 600.0;
  char* end = nullptr;
  const double s = std::strtod(env, &end);
  if (*end != '\0' || !(s > 0))
    fail("[mpi] MOGRAD_MPI_TIMEOUT='{}' is not a number of seconds (expected a number > 0)", env);
  return s;
}

long stall_from_environment(int rank) {
  const char* env = std::getenv("MOGRAD_TEST_MPI_STALL");
  if (!env || !*env) return 0;
  const std::string s = env;
  const auto colon = s.find(':');
  if (colon == std::string::npos) fail("[mpi] MOGRAD_TEST_MPI_STALL='{}' is not RANK:EXCHANGE", s);
  return std::atoi(s.substr(0, colon).c_str()) == rank ? std::atol(s.c_str() + colon + 1) : 0;
}

void check(int code, const char* call, const std::string& what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  fail("[mpi] {} failed during {}: {}", call, what, std::string(text, static_cast<std::size_t>(length)));
}

}  // namespace

MpiRanks::MpiRanks() : timeout_seconds_(timeout_from_environment()) {
  // Errors come back as codes, so that they become mograd::Error with a message.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  stall_at_ = stall_from_environment(rank_);
}

void MpiRanks::wait(MPI_Request& request, const std::string& what, bool deadline_applies,
                    const std::function<void()>& while_waiting) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const auto deadline = start + std::chrono::duration<double>(timeout_seconds_);
  auto next_check = start + std::chrono::seconds(1);
  for (int polls = 0;; ++polls) {
    int done = 0;
    check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test", what);
    if (done) return;
    if (while_waiting && clock::now() > next_check) {
      while_waiting();
      next_check = clock::now() + std::chrono::seconds(1);
    }
    if (deadline_applies && clock::now() > deadline)
      fail("[mpi] not every rank reached {} within {} s (MOGRAD_MPI_TIMEOUT): a rank is stuck, gone or "
           "on another path; stopping the job",
           what, timeout_seconds_);
    // Spin first (a step's exchange usually completes within microseconds of the last
    // rank's arrival), then sleep so that a long wait leaves the core to the others.
    if (polls > 1000) std::this_thread::sleep_for(std::chrono::microseconds(polls > 20000 ? 1000 : 50));
  }
}

std::vector<std::vector<std::byte>> MpiRanks::all_gather(std::span<const std::byte> mine, const std::string& what) {
  if (++exchanges_ == stall_at_)
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  if (mine.size() > static_cast<std::size_t>(INT_MAX)) fail("[mpi] {}: {} bytes are more than one exchange carries", what, mine.size());
  const int n = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size_));
  MPI_Request request;
  check(MPI_Iallgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD, &request), "MPI_Iallgather", what);
  wait(request, what);
  std::vector<int> displacements(counts.size());
  long long total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    if (counts[r] < 0) fail("[mpi] {}: rank {} announced {} bytes", what, r, counts[r]);
    displacements[r] = static_cast<int>(total);
    total += counts[r];
    if (total > INT_MAX) fail("[mpi] {}: the ranks' {} bytes together are more than one exchange carries", what, total);
  }
  std::vector<std::byte> all(static_cast<std::size_t>(total));
  check(MPI_Iallgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displacements.data(), MPI_BYTE,
                        MPI_COMM_WORLD, &request),
        "MPI_Iallgatherv", what);
  wait(request, what);
  std::vector<std::vector<std::byte>> out;
  for (std::size_t r = 0; r < counts.size(); ++r)
    out.emplace_back(all.begin() + displacements[r], all.begin() + displacements[r] + counts[r]);
  return out;
}

void MpiRanks::wait_for_every_rank(const std::string& what, const std::function<void()>& while_waiting) {
  MPI_Request request;
  check(MPI_Ibarrier(MPI_COMM_WORLD, &request), "MPI_Ibarrier", what);
  wait(request, what, false, while_waiting);
}

void MpiRanks::abort(int exit_code) {
  MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::_Exit(exit_code);  // MPI_Abort does not return; should it, the process must not run on
}

}  // namespace mograd
