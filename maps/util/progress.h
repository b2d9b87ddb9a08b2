// Progress on a terminal for long jobs: "label  done/total  ETA". Thread-safe.
#ifndef VLOC_UTIL_PROGRESS_H_
#define VLOC_UTIL_PROGRESS_H_

#include <cstddef>
#include <mutex>
#include <string>

#include "common/timer.h"

namespace vloc {

class Progress {
 public:
  // Prints to stderr unless `quiet`. When stderr is not a terminal it prints a
  // line every ~10% instead of redrawing one line.
  Progress(std::string label, size_t total, bool quiet);
  void Advance(size_t n = 1);
  void Finish();

 private:
  void Print(bool final_line);
  std::string label_;
  size_t total_;
  size_t done_ = 0;
  bool quiet_;
  bool tty_;
  int last_decile_ = -1;
  bool finished_ = false;
  Timer timer_;
  std::mutex mu_;
};

}  // namespace vloc

#endif  // VLOC_UTIL_PROGRESS_H_
