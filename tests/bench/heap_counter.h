// A counting heap for benchmarks: heap_counter.cc defines malloc, free, calloc,
// realloc and the aligned allocators in the executable that links it, so every
// allocation of the process (libvloc, OpenCV, libstdc++'s operator new, which
// calls malloc) goes through it and on to glibc's __libc_* functions. It keeps
// the bytes live (malloc_usable_size of each block) and their peak.
//
// What it does not see: memory a library maps itself (mmap), thread stacks,
// and code and data pages of the libraries. OpenCV allocates its Mats with
// posix_memalign or malloc, so its image pyramids are counted.
//
// Link heap_counter.cc into an executable only (never into a library), and
// only into a benchmark: every allocation pays two atomic operations.
#ifndef VLOC_TESTS_BENCH_HEAP_COUNTER_H_
#define VLOC_TESTS_BENCH_HEAP_COUNTER_H_

#include <cstdint>

namespace vloc {
namespace bench {

// Bytes in blocks handed out and not yet freed.
int64_t HeapLive();
// The largest HeapLive() since the last ResetHeapPeak() (or the start).
int64_t HeapPeak();
// Starts a new peak at the bytes live now.
void ResetHeapPeak();
// Allocation calls so far (malloc, calloc, realloc, aligned).
uint64_t HeapAllocations();
// True when this executable's malloc is the one the process uses (an
// allocation through operator new moved the count).
bool HeapCounterActive();

}  // namespace bench
}  // namespace vloc

#endif  // VLOC_TESTS_BENCH_HEAP_COUNTER_H_
