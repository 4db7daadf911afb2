#include "tensor/parallel.h"

#include <Eigen/Core>
#include <cstdlib>
#include <string>
#include <thread>

#include "tensor/error.h"

namespace mograd {
namespace {

int threads_from_environment() {
  int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const char* env = std::getenv("MOGRAD_THREADS");
  if (!env || !*env) return cores;
  char* end = nullptr;
  long n = std::strtol(env, &end, 10);
  if (*end != '\0' || n < 1 || n > 1024)
    fail("MOGRAD_THREADS='{}' is not a thread count (expected a whole number from 1 to 1024)", env);
  return static_cast<int>(n);
}

int& current() {
  static int n = [] {
    int t = threads_from_environment();
    Eigen::setNbThreads(t);
    return t;
  }();
  return n;
}

}  // namespace

int num_threads() { return current(); }

void set_num_threads(int n) {
  if (n < 1) fail("thread count must be at least 1, got {}", n);
  current() = n;
  Eigen::setNbThreads(n);
}

}  // namespace mograd
