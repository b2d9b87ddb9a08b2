// The counting heap of heap_counter.h. glibc removed __malloc_hook (2.34), so
// this interposes the allocation functions themselves: an executable's
// definitions take precedence over libc.so's for every library in the process,
// and glibc exports its own implementations as __libc_malloc and friends.
#include "heap_counter.h"

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(size_t size);
void __libc_free(void* p);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void* __libc_valloc(size_t size);
void* __libc_pvalloc(size_t size);
}

namespace {

// Constant-initialised, so allocations before main (static constructors of
// the libraries) are counted too.
std::atomic<int64_t> g_live{0};
std::atomic<int64_t> g_peak{0};
std::atomic<uint64_t> g_calls{0};

inline void Added(void* p) {
  if (p == nullptr) return;
  g_calls.fetch_add(1, std::memory_order_relaxed);
  const int64_t n = int64_t(malloc_usable_size(p));
  const int64_t live = g_live.fetch_add(n, std::memory_order_relaxed) + n;
  int64_t peak = g_peak.load(std::memory_order_relaxed);
  while (live > peak && !g_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
}

inline void Removed(void* p) {
  if (p != nullptr) g_live.fetch_sub(int64_t(malloc_usable_size(p)), std::memory_order_relaxed);
}

bool IsPowerOfTwo(size_t a) { return a != 0 && (a & (a - 1)) == 0; }

}  // namespace

extern "C" {

void* malloc(size_t size) {
  void* p = __libc_malloc(size);
  Added(p);
  return p;
}

void free(void* p) {
  Removed(p);
  __libc_free(p);
}

void* calloc(size_t n, size_t size) {
  void* p = __libc_calloc(n, size);
  Added(p);
  return p;
}

void* realloc(void* p, size_t size) {
  // Counted as a free and an allocation: the peak sees both blocks only when
  // glibc really moves the block, which it does by allocating first; being
  // one block short there is the price of not copying glibc's logic.
  if (p != nullptr && size == 0) {  // glibc's realloc(p, 0) frees p
    free(p);
    return nullptr;
  }
  const int64_t before = p != nullptr ? int64_t(malloc_usable_size(p)) : 0;
  void* q = __libc_realloc(p, size);
  if (q == nullptr) return nullptr;  // p is untouched
  g_live.fetch_sub(before, std::memory_order_relaxed);
  Added(q);
  return q;
}

void* memalign(size_t alignment, size_t size) {
  void* p = __libc_memalign(alignment, size);
  Added(p);
  return p;
}

void* aligned_alloc(size_t alignment, size_t size) {
  void* p = __libc_memalign(alignment, size);
  Added(p);
  return p;
}

int posix_memalign(void** out, size_t alignment, size_t size) {
  if (!IsPowerOfTwo(alignment) || alignment % sizeof(void*) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  Added(p);
  *out = p;
  return 0;
}

void* valloc(size_t size) {
  void* p = __libc_valloc(size);
  Added(p);
  return p;
}

void* pvalloc(size_t size) {
  void* p = __libc_pvalloc(size);
  Added(p);
  return p;
}

}  // extern "C"

namespace vloc {
namespace bench {

int64_t HeapLive() { return g_live.load(std::memory_order_relaxed); }
int64_t HeapPeak() { return g_peak.load(std::memory_order_relaxed); }
void ResetHeapPeak() { g_peak.store(g_live.load(std::memory_order_relaxed), std::memory_order_relaxed); }
uint64_t HeapAllocations() { return g_calls.load(std::memory_order_relaxed); }

bool HeapCounterActive() {
  const uint64_t before = HeapAllocations();
  int* volatile p = new int(1);
  const bool moved = HeapAllocations() != before;
  delete p;
  return moved;
}

}  // namespace bench
}  // namespace vloc
