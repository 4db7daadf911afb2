#pragma once
// A caching allocator for tensor storage.
//
// Why: glibc returns large freed blocks to the OS (mmap threshold) and the next training
// step page-faults them back in. Keeping freed blocks in per-size free lists makes a
// steady-state training step allocation-free after its first iteration.
//
// Sizes are rounded up to a size class (64-byte multiples up to 1 KiB, then 8 classes per
// power of two, so at most 12.5 % is wasted) and every block is 64-byte aligned.
#include <cstddef>
#include <cstdint>

namespace mograd {

struct PoolStats {
  std::size_t live_bytes = 0;    // handed out and not yet returned
  std::size_t cached_bytes = 0;  // returned and kept for reuse
  std::uint64_t hits = 0;        // allocations served from the cache
  std::uint64_t misses = 0;      // allocations that went to the system
};

namespace storage_pool {

// Returns a 64-byte-aligned block of at least `bytes` bytes; never null (throws on OOM).
void* allocate(std::size_t bytes);
// Gives a block back; `bytes` must be the size it was allocated with.
void release(void* ptr, std::size_t bytes);
// The size class `bytes` is rounded to.
std::size_t size_class(std::size_t bytes);
// Frees every cached block back to the system.
void empty_cache();
PoolStats stats();

}  // namespace storage_pool
}  // namespace mograd
