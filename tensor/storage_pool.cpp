#include "tensor/storage_pool.h"

#include <bit>
#include <cstdlib>
#include <mutex>
#include <new>
#include <unordered_map>
#include <vector>

namespace mograd::storage_pool {
namespace {

constexpr std::size_t kAlign = 64;

struct Pool {
  std::mutex mutex;
  std::unordered_map<std::size_t, std::vector<void*>> free_lists;
  PoolStats stats;

  ~Pool() {
    for (auto& [size, blocks] : free_lists)
      for (void* p : blocks) std::free(p);
  }
};

Pool& pool() {
  static Pool* p = new Pool;  // never destroyed: tensors in static storage may outlive main()
  return *p;
}

}  // namespace

std::size_t size_class(std::size_t bytes) {
  if (bytes == 0) bytes = 1;
  if (bytes <= 1024) return (bytes + kAlign - 1) / kAlign * kAlign;
  // 8 classes between consecutive powers of two.
  std::size_t top = std::bit_floor(bytes);
  std::size_t step = top / 8;
  return (bytes + step - 1) / step * step;
}

void* allocate(std::size_t bytes) {
  std::size_t cls = size_class(bytes);
  Pool& p = pool();
  {
    std::lock_guard lock(p.mutex);
    auto it = p.free_lists.find(cls);
    if (it != p.free_lists.end() && !it->second.empty()) {
      void* ptr = it->second.back();
      it->second.pop_back();
      p.stats.cached_bytes -= cls;
      p.stats.live_bytes += cls;
      ++p.stats.hits;
      return ptr;
    }
    p.stats.live_bytes += cls;
    ++p.stats.misses;
  }
  void* ptr = std::aligned_alloc(kAlign, cls);
  if (!ptr) {
    empty_cache();  // one retry with the cache handed back
    ptr = std::aligned_alloc(kAlign, cls);
    if (!ptr) throw std::bad_alloc();
  }
  return ptr;
}

void release(void* ptr, std::size_t bytes) {
  if (!ptr) return;
  std::size_t cls = size_class(bytes);
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  p.free_lists[cls].push_back(ptr);
  p.stats.live_bytes -= cls;
  p.stats.cached_bytes += cls;
}

void empty_cache() {
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  for (auto& [size, blocks] : p.free_lists) {
    for (void* b : blocks) std::free(b);
    p.stats.cached_bytes -= size * blocks.size();
    blocks.clear();
  }
}

PoolStats stats() {
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  return p.stats;
}

}  // namespace mograd::storage_pool
