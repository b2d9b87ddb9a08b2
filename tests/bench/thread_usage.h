// What the calling thread has used so far, for the benchmarks that set a
// speed-up beside its check on a shared machine.
#ifndef VLOC_TESTS_BENCH_THREAD_USAGE_H_
#define VLOC_TESTS_BENCH_THREAD_USAGE_H_

#include <sys/resource.h>
#include <time.h>

namespace vloc::bench {

// CPU time of the calling thread, ms: unlike wall time, not inflated by other
// processes on a shared machine (the library's stage times are wall times).
inline double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

// Minor page faults of the calling thread so far. An extractor that allocates
// its pyramid per call pays them again whenever the allocator has handed the
// memory back to the kernel (glibc does, between calls that free large blocks).
inline double ThreadMinorFaults() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return double(u.ru_minflt);
}

}  // namespace vloc::bench

#endif  // VLOC_TESTS_BENCH_THREAD_USAGE_H_
