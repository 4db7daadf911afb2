#include "train/loop/rank_heartbeat.h"

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <system_error>

#include "tensor/error.h"
#include "train/io/text_file.h"
#include "train/loop/ranks.h"

namespace mograd {
namespace {

bool told_to_stop(int rank) {
  const char* env = std::getenv("MOGRAD_TEST_RANK_STOP");
  return env && *env && std::atoi(env) == rank;
}

// A heartbeat file's text; "" when it is missing (not written yet) or cannot be read.
std::string read_heartbeat(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (in) text << in.rdbuf();
  return text.str();
}

// What a heartbeat's text "COUNT\nWHAT\n" says the rank does.
std::string said(const std::string& text) {
  const auto from = text.find('\n');
  if (from == std::string::npos) return "nothing yet (it never beat)";
  return text.substr(from + 1, text.find('\n', from + 1) - from - 1);
}

}  // namespace

RankHeartbeat::RankHeartbeat(std::filesystem::path dir, std::string run_id)
    : dir_(std::move(dir)),
      run_id_(std::move(run_id)),
      rank_(ranks().rank()),
      size_(ranks().size()),
      timeout_seconds_(ranks().timeout_seconds()),
      stop_self_(told_to_stop(rank_)) {
  std::filesystem::create_directories(dir_);
  const auto start = std::chrono::steady_clock::now();
  for (int r = 0; r < size_; ++r)
    if (r != rank_) seen_[r] = {"", start};  // a rank that never beats is late from now on
  beat();
  thread_ = std::thread([this] {
    const auto period = std::chrono::duration<double>(std::min(timeout_seconds_ / 6.0, 10.0));
    auto next = std::chrono::steady_clock::now() + period;
    while (!stop_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // short, so that the destructor need not wait
      if (std::chrono::steady_clock::now() < next) continue;
      beat();
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    }
  });
}

RankHeartbeat::~RankHeartbeat() {
  stop_ = true;
  thread_.join();
  std::error_code ignored;
  std::filesystem::remove(path_of(rank_), ignored);
}

std::string RankHeartbeat::path_of(int rank) const {
  return (dir_ / fmt::format("rank{}.{}.alive", rank, run_id_)).string();
}

void RankHeartbeat::doing(const std::string& what) {
  {
    const std::lock_guard lock(mutex_);
    doing_ = what;
  }
  beat();  // at once: what a rank that stops next said last is what the others report
  if (stop_self_) std::raise(SIGSTOP);
}

void RankHeartbeat::beat() {
  const std::lock_guard lock(mutex_);  // over the write too: the thread and doing() both beat
  const std::string text = fmt::format("{}\n{}\n", ++beats_, doing_);
  try {
    write_text_atomically(path_of(rank_), text);
  } catch (const std::exception&) {
    // A write that fails (the shared directory gone) is a beat missed: the others notice.
  }
}

void RankHeartbeat::check_others() {
  const auto now = std::chrono::steady_clock::now();
  for (auto& [rank, seen] : seen_) {
    const std::string text = read_heartbeat(path_of(rank));  // "" (not written yet): as if unchanged
    if (!text.empty() && text != seen.text) {
      seen = {text, now};
      continue;
    }
    const double silent = std::chrono::duration<double>(now - seen.since).count();
    if (silent <= timeout_seconds_) continue;
    fail("[repro] rank {} of {} has not answered for {:.0f} s (MOGRAD_MPI_TIMEOUT {} s), the last it said being {}: "
         "its process or machine is stopped, gone or cut off from {}; stopping the job; the steps that finished are "
         "kept, continue with the same command and --resume",
         rank, size_, silent, timeout_seconds_, said(seen.text), dir_.string());
  }
}

void wait_for_every_rank(Ranks& ranks, const std::string& what, RankHeartbeat* heartbeat) {
  if (!heartbeat) return ranks.wait_for_every_rank(what);
  heartbeat->doing("waiting for every rank to finish " + what);
  ranks.wait_for_every_rank(what, [heartbeat] { heartbeat->check_others(); });
}

}  // namespace mograd
