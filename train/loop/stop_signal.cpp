#include "train/loop/stop_signal.h"

#include <atomic>
#include <csignal>
#include <utility>

namespace mograd {
namespace {

std::atomic<int> g_requested{0};
struct sigaction g_old_int, g_old_term;

// Async-signal-safe: an atomic store, or back to the default action and the signal again.
void on_signal(int signal) {
  int none = 0;
  if (!g_requested.compare_exchange_strong(none, signal)) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
  }
}

}  // namespace

StopSignals::StopSignals() {
  g_requested = 0;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sa.sa_flags = SA_RESTART;  // a read the signal lands in carries on
  sigemptyset(&sa.sa_mask);
  // A signal the process was started ignoring (SIGINT in a background job of a shell
  // without job control) stays ignored, as the shell meant.
  for (auto [signal, old] : {std::pair{SIGINT, &g_old_int}, std::pair{SIGTERM, &g_old_term}}) {
    sigaction(signal, nullptr, old);
    if (old->sa_handler != SIG_IGN) sigaction(signal, &sa, nullptr);
  }
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int StopSignals::requested() { return g_requested.load(); }

const char* signal_name(int signal) { return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "a signal"; }

}  // namespace mograd
