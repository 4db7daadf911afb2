#include "tensor/storage_pool.h"

#include <algorithm>
#include <array>
#include <atomic>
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
  PoolStats stats;  // of the shared lists, plus what exited threads' caches handed back
};

Pool& pool() {
  static Pool* p = new Pool;  // never destroyed: tensors in static storage may outlive main()
  return *p;
}

// Small blocks (≤ 4 KiB: a graph's scalars, gradients of biases) are served from a cache
// per thread first, without taking the pool's lock: a training step allocates thousands of
// them, and the uncontended lock alone cost ~8 % of recording and back-propagating a tiny op.
// A graph frees its thousands of small tensors at once and allocates them again on the next
// step, so a thread's lists are deep; past this depth blocks go to the shared lists, which
// bounds what one thread can hold back from the others.
constexpr int kThreadClasses = 33;  // the class indices of sizes up to 4 KiB
constexpr std::size_t kThreadCacheDepth = 4096;

// A counter written by its own thread only and read by stats() from any thread.
struct Counter {
  std::atomic<std::int64_t> value{0};
  void add(std::int64_t d) { value.store(value.load(std::memory_order_relaxed) + d, std::memory_order_relaxed); }
  std::int64_t get() const { return value.load(std::memory_order_relaxed); }
};

struct ThreadCache {
  std::array<std::vector<void*>, kThreadClasses> lists;
  Counter live, cached, hits, misses;

  ThreadCache();
  ~ThreadCache();
};

struct Registry {
  std::mutex mutex;
  std::vector<ThreadCache*> caches;
};

Registry& registry() {
  static Registry* r = new Registry;
  return *r;
}

ThreadCache::ThreadCache() {
  std::lock_guard lock(registry().mutex);
  registry().caches.push_back(this);
}

// A thread that ends hands its blocks and its counts to the shared pool.
ThreadCache::~ThreadCache() {
  {
    std::lock_guard lock(registry().mutex);
    auto& v = registry().caches;
    v.erase(std::remove(v.begin(), v.end(), this), v.end());
  }
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  for (int i = 0; i < kThreadClasses; ++i)
    p.free_lists[i].insert(p.free_lists[i].end(), lists[i].begin(), lists[i].end());
  p.stats.live_bytes += static_cast<std::size_t>(live.get());
  p.stats.cached_bytes += static_cast<std::size_t>(cached.get());
  p.stats.hits += static_cast<std::uint64_t>(hits.get());
  p.stats.misses += static_cast<std::uint64_t>(misses.get());
}

// The calling thread's cache, or null once the thread is exiting (tensors in static storage
// are destroyed after the main thread's thread_locals: they go to the shared pool). The
// pointer and the flag are trivially destructible, so they stay valid through that.
thread_local ThreadCache* t_cache = nullptr;
thread_local bool t_cache_closed = false;

struct ThreadCacheOwner {
  ~ThreadCacheOwner() {
    delete t_cache;
    t_cache = nullptr;
    t_cache_closed = true;
  }
};

ThreadCache* thread_cache() {
  if (t_cache || t_cache_closed) return t_cache;
  thread_local ThreadCacheOwner owner;
  t_cache = new ThreadCache;
  return t_cache;
}

}  // namespace

std::size_t size_class(std::size_t bytes) { return classify(bytes).bytes; }

void* allocate(std::size_t bytes) {
  SizeClass cls = classify(bytes);
  ThreadCache* cache = cls.index < kThreadClasses ? thread_cache() : nullptr;
  if (cache && !cache->lists[cls.index].empty()) {
    void* ptr = cache->lists[cls.index].back();
    cache->lists[cls.index].pop_back();
    cache->live.add(static_cast<std::int64_t>(cls.bytes));
    cache->cached.add(-static_cast<std::int64_t>(cls.bytes));
    cache->hits.add(1);
    return ptr;
  }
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
  ThreadCache* cache = cls.index < kThreadClasses ? thread_cache() : nullptr;
  if (cache && cache->lists[cls.index].size() < kThreadCacheDepth) {
    cache->lists[cls.index].push_back(ptr);
    cache->live.add(-static_cast<std::int64_t>(cls.bytes));
    cache->cached.add(static_cast<std::int64_t>(cls.bytes));
    return;
  }
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  p.free_lists[cls.index].push_back(ptr);
  p.stats.live_bytes -= cls.bytes;
  p.stats.cached_bytes += cls.bytes;
}

void empty_cache() {
  if (ThreadCache* tc = thread_cache()) {
    for (std::vector<void*>& blocks : tc->lists) {
      for (void* b : blocks) std::free(b);
      blocks.clear();
    }
    tc->cached.add(-tc->cached.get());
  }
  Pool& p = pool();
  std::lock_guard lock(p.mutex);
  for (std::vector<void*>& blocks : p.free_lists) {
    for (void* b : blocks) std::free(b);
    blocks.clear();
  }
  p.stats.cached_bytes = 0;
}

PoolStats stats() {
  PoolStats s;
  {
    Pool& p = pool();
    std::lock_guard lock(p.mutex);
    s = p.stats;
  }
  std::lock_guard lock(registry().mutex);
  for (const ThreadCache* tc : registry().caches) {
    s.live_bytes += static_cast<std::size_t>(tc->live.get());
    s.cached_bytes += static_cast<std::size_t>(tc->cached.get());
    s.hits += static_cast<std::uint64_t>(tc->hits.get());
    s.misses += static_cast<std::uint64_t>(tc->misses.get());
  }
  return s;
}

}  // namespace mograd::storage_pool
