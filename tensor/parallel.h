#pragma once
// The process-wide thread count and the one parallel loop kernels use.
//
// The count comes from MOGRAD_THREADS (default: all cores) and can be changed with
// set_num_threads (the CLI's --threads). It drives both OpenMP loops and Eigen's GEMM.
//
// Determinism rule for kernels: split work over outputs that do not overlap, and when a
// reduction must be split, split it into chunks whose size does not depend on the thread
// count and add the partial results in a fixed order.
#include <algorithm>
#include <cstdint>
#include <exception>
#include <utility>
#include <omp.h>

namespace mograd {

int num_threads();
void set_num_threads(int n);

// Below this many elements an elementwise kernel stays on one thread: waking the team
// costs more than it saves.
inline constexpr std::int64_t kParallelGrain = 1 << 15;
// Elementwise kernels cut their pieces at multiples of this many elements. A vectorised
// kernel treats a piece's ragged tail with scalar code, which may round differently from
// the SIMD body (FMA contraction): with aligned boundaries every element goes through the
// same code path at any thread count, so results are bit-identical.
inline constexpr std::int64_t kElementAlign = 64;

// Calls body(begin, end) over [0, n) cut into contiguous pieces, in parallel when n is at
// least `grain` (and at least 2); inner piece boundaries are multiples of `align`. Pieces never overlap, so
// results do not depend on the thread count.
// An exception thrown by a piece is rethrown here, after the team has finished (an
// exception escaping an OpenMP region would terminate the process).
template <class Body>
void parallel_for(std::int64_t n, std::int64_t grain, Body&& body, std::int64_t align = 1) {
  int threads = num_threads();
  if (n < std::max<std::int64_t>(grain, 2) || threads == 1 || omp_in_parallel()) {  // one unit cannot be split
    body(std::int64_t{0}, n);
    return;
  }
  std::exception_ptr error;
#pragma omp parallel num_threads(threads)
  {
    int t = omp_get_thread_num(), nt = omp_get_num_threads();
    auto boundary = [&](int k) { return k == nt ? n : n * k / nt / align * align; };
    std::int64_t begin = boundary(t), end = boundary(t + 1);
    try {
      if (begin < end) body(begin, end);
    } catch (...) {
#pragma omp critical(mograd_parallel_for_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

// parallel_for over the elements of a flat buffer, cut at kElementAlign boundaries.
template <class Body> void parallel_for_elements(std::int64_t n, Body&& body) {
  parallel_for(n, kParallelGrain, std::forward<Body>(body), kElementAlign);
}

}  // namespace mograd
