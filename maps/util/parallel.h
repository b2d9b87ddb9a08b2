// ParallelFor: runs fn(i) for i in [0, n) on `threads` threads (0 = all cores),
// dynamically scheduled. The first exception thrown by fn is rethrown after all
// threads stop taking work.
#ifndef VLOC_UTIL_PARALLEL_H_
#define VLOC_UTIL_PARALLEL_H_

#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace vloc {

inline unsigned ResolveThreads(unsigned threads) {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw > 0 ? hw : 1;
}

// fn(i, worker) with worker in [0, threads): for per-thread state such as one
// localizer per worker.
template <typename Fn>
void ParallelForWithWorker(size_t n, unsigned threads, Fn&& fn) {
  threads = ResolveThreads(threads);
  if (threads > n) threads = unsigned(n);
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mu;
  auto work = [&](unsigned worker) {
    for (;;) {
      if (failed.load()) return;
      const size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        fn(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mu);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  if (threads <= 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t) pool.emplace_back(work, t);
    for (std::thread& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

template <typename Fn>
void ParallelFor(size_t n, unsigned threads, Fn&& fn) {
  ParallelForWithWorker(n, threads, [&fn](size_t i, unsigned) { fn(i); });
}

}  // namespace vloc

#endif  // VLOC_UTIL_PARALLEL_H_
