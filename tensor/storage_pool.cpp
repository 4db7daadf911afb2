#include "tensor/storage_pool.h"

#include <array>
#include <bit>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

namespace mograd::storage_pool {
namespace {

constexpr std::size_t kAlign = 64;
constexpr std::size_t kSmall = 1024;  // up to here: 64-byte steps (16 classes)
constexpr int kClassesPerOctave = 8;
constexpr int kClasses = 16 + kClassesPerOctave * 55;  // every size below 2^64

struct SizeClass {
  std::size_t bytes;
  int index;  // into Pool::free_lists: a flat array, so a lookup is arithmetic, not a hash
};

SizeClass classify(std::size_t bytes) {
  if (bytes == 0) bytes = 1;
  if (bytes <= kSmall) {
    std::size_t n = (bytes + kAlign - 1) / kAlign;
    return {n * kAlign, static_cast<int>(n - 1)};
  }
  // 8 classes per octave [top, 2·top): k·top/8 for k = 9..16 (k = 16 is the next octave's
  // first class, and gets the same index either way).
  std::size_t top = std::bit_floor(bytes);
  std::size_t step = top / kClassesPerOctave;
  std::size_t k = (bytes + step - 1) / step;
  int octave = std::countr_zero(top) - std::countr_zero(kSmall);
  return {k * step, 16 + octave * kClassesPerOctave + static_cast<int>(k) - kClassesPerOctave};
}

struct Pool {
  std::mutex mutex;
  std::array<std::vector<void*>, kClasses> free_lists;
  PoolStats stats;
};

Pool& pool() {
  static Pool* p = new Pool;  // never destroyed: tensors in static storage may outlive main()
  return *p;
}

}  // namespace

std::size_t size_class(std::size_t bytes) { return classify(bytes).bytes; }

void* allocate(std::size_t bytes) {
  SizeClass cls = classify(bytes);
  Pool& p = pool();
  {
    std::lock_guard lock(p.mutex);
    std::vector<void*>& list = p.free_lists[cls.index];
    p.stats.live_bytes += cls.bytes;
    if (!list.empty()) {
      void* ptr = list.back();
      list.pop_back();
      p.stats.cached_bytes -= cls.bytes;
      ++p.stats.hits;
      return ptr;
    }
    ++p.stats.misses;
  }
  void* ptr = std::aligned_alloc(kAlign, cls.bytes);
  if (!ptr) {
    empty_cache();  // one retry with the cache handed back
    ptr = std::aligned_alloc(kAlign, cls.bytes);
    if (!ptr) throw std::bad_alloc();
  }
  return ptr;
}

void release(void* ptr, std::size_t bytes) {
  if (!ptr) return;
  SizeClass cls = classify(bytes);
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  p.free_lists[cls.index].push_back(ptr);
  p.stats.live_bytes -= cls.bytes;
  p.stats.cached_bytes += cls.bytes;
}

void empty_cache() {
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  for (std::vector<void*>& blocks : p.free_lists) {
    for (void* b : blocks) std::free(b);
    blocks.clear();
  }
  p.stats.cached_bytes = 0;
}

PoolStats stats() {
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  return p.stats;
}

}  // namespace mograd::storage_pool
