#include "util/progress.h"

#include <unistd.h>

#include <cstdio>

namespace vloc {

Progress::Progress(std::string label, size_t total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet), tty_(isatty(2) != 0) {}

void Progress::Advance(size_t n) {
  std::lock_guard<std::mutex> lock(mu_);
  done_ += n;
  Print(false);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  finished_ = true;
  Print(true);
}

void Progress::Print(bool final_line) {
  if (quiet_ || total_ == 0) return;
  const double elapsed_s = timer_.ElapsedMs() / 1000.0;
  const double eta_s = done_ > 0 ? elapsed_s * double(total_ - done_) / double(done_) : 0.0;
  if (!tty_) {
    const int decile = int(10 * done_ / total_);
    if (!final_line && decile == last_decile_) return;
    last_decile_ = decile;
  }
  if (final_line) {
    std::fprintf(stderr, "%s%s  %zu/%zu  done in %.1f s\n", tty_ ? "\r" : "", label_.c_str(),
                 done_, total_, elapsed_s);
  } else {
    std::fprintf(stderr, "%s%s  %zu/%zu  %.0f%%  ETA %.0f s%s", tty_ ? "\r" : "",
                 label_.c_str(), done_, total_, 100.0 * double(done_) / double(total_), eta_s,
                 tty_ ? "   " : "\n");
  }
  std::fflush(stderr);
}

}  // namespace vloc
