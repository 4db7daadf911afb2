#pragma once
// A liveness signal between the ranks of one job, through a directory every rank shares: for
// waits that may rightly last for hours (mograd repro's ranks wait for each other's steps, a
// training each), where a deadline on the wait itself would fire on a long step rather than
// on a stuck rank.
//
// While it lives, a rank's heartbeat rewrites DIR/rank<k>.<run>.alive with a counter and
// what the rank is doing, every timeout / 6 seconds (at most 10), from a thread of its own.
// check_others() fails, naming the rank and its step, when another rank's counter has not
// moved for ranks().timeout_seconds() by this rank's clock (the machines' clocks need not
// agree): its process or machine has stopped, or lost the shared directory. A step stuck in
// a live process (an endless loop) keeps its heartbeat: that cannot be told from a long step.
//
// Fault injection (tests only): MOGRAD_TEST_RANK_STOP=R makes rank R stop its own process
// (SIGSTOP, every thread: a machine that froze) the first time it says what it does.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>

namespace mograd {

class Ranks;

class RankHeartbeat {
 public:
  RankHeartbeat(std::filesystem::path dir, std::string run_id);
  ~RankHeartbeat();  // stops beating and removes this rank's file
  RankHeartbeat(const RankHeartbeat&) = delete;
  RankHeartbeat& operator=(const RankHeartbeat&) = delete;

  // What this rank does from now on, for the others' message ("on step 3 (train the
  // cleaner)"), written at once.
  void doing(const std::string& what);
  // Fails when a rank's heartbeat has stood still for the timeout (see above).
  void check_others();

 private:
  std::string path_of(int rank) const;
  void beat();

  std::filesystem::path dir_;
  std::string run_id_;
  // The job's, kept: during a step ranks() is the rank alone (AloneAmongRanks), and the
  // beating thread runs through the steps.
  int rank_, size_;
  double timeout_seconds_;
  std::mutex mutex_;
  std::string doing_ = "starting";
  long beats_ = 0;
  std::atomic<bool> stop_{false};
  bool stop_self_;  // MOGRAD_TEST_RANK_STOP names this rank
  struct Seen {
    std::string text;
    std::chrono::steady_clock::time_point since;
  };
  std::map<int, Seen> seen_;  // the other ranks' last contents and when they last changed
  std::thread thread_;
};

// ranks.wait_for_every_rank(what), telling `heartbeat` (when given) that this rank waits and
// checking the others' while it does.
void wait_for_every_rank(Ranks& ranks, const std::string& what, RankHeartbeat* heartbeat);

}  // namespace mograd
