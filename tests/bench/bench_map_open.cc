// bench_map_open: vloc_map_open time, cold (the file's pages evicted from the
// page cache with posix_fadvise(DONTNEED) before each open) and warm, for each
// map file given. Prints one row per file with medians, the page faults that
// read the disk during a cold open, and the resident memory an open adds.
//
//   bench_map_open MAP.vloc [MAP2.vloc ...] [--repeats N]
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "vloc/vloc.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

bool Evict(const char* path) {
  const int fd = open(path, O_RDONLY);
  if (fd < 0) return false;
  fdatasync(fd);
  const bool ok = posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED) == 0;
  close(fd);
  return ok;
}

// Resident memory of this process (VmRSS, KB), or -1.
long RssKb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  long kb = -1;
  while (std::fgets(line, sizeof(line), f)) {
    if (std::strncmp(line, "VmRSS:", 6) == 0) kb = std::atol(line + 6);
  }
  std::fclose(f);
  return kb;
}

// One open's time; with `rss_kb`, also how much resident memory the open map
// adds (its pages that open touched), measured before it is closed.
// With `major_faults`, the page faults that had to read the disk.
double OpenMs(const char* path, bool* ok, long* rss_kb = nullptr, long* major_faults = nullptr) {
  vloc_map* map = nullptr;
  char msg[256];
  const long rss0 = rss_kb ? RssKb() : 0;
  struct rusage u0, u1;
  getrusage(RUSAGE_SELF, &u0);
  const auto t0 = std::chrono::steady_clock::now();
  const vloc_status s = vloc_map_open(path, &map, msg, sizeof(msg));
  const auto t1 = std::chrono::steady_clock::now();
  getrusage(RUSAGE_SELF, &u1);
  if (major_faults) *major_faults = u1.ru_majflt - u0.ru_majflt;
  if (rss_kb) *rss_kb = RssKb() - rss0;
  *ok = s == VLOC_OK;
  if (!*ok) std::fprintf(stderr, "%s\n", msg);
  vloc_map_close(map);
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  // Only the public API and CLI11: this benchmark links the shared library.
  CLI::App app("vloc_map_open time, cold and warm, median over repeats.", "bench_map_open");
  app.set_version_flag("--version", std::to_string(vloc_version_number()));
  int repeats = 7;
  std::vector<std::string> file_args;
  app.add_option("maps", file_args, "Map files")->required();
  app.add_option("--repeats", repeats)->check(CLI::Range(1, 1000));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::vector<const char*> files;
  for (const std::string& f : file_args) files.push_back(f.c_str());
  std::printf("%-48s %10s %12s %12s %10s %12s %12s\n", "map", "MB", "cold ms", "warm ms",
              "warm GB/s", "cold faults", "open RSS KB");
  for (const char* f : files) {
    struct stat st;
    if (stat(f, &st) != 0) {
      std::fprintf(stderr, "%s: missing\n", f);
      return 1;
    }
    std::vector<double> cold, warm, faults;
    bool ok = true;
    for (int r = 0; r < repeats && ok; ++r) {
      if (!Evict(f)) std::fprintf(stderr, "warning: could not evict %s\n", f);
      long major = 0;
      cold.push_back(OpenMs(f, &ok, nullptr, &major));
      faults.push_back(double(major));
    }
    // The resident memory an open adds, the file's pages all in the page cache
    // (a map of schema 5 touches a few; one of schema 4 all of them).
    long rss_kb = 0;
    OpenMs(f, &ok, &rss_kb);
    for (int r = 0; r < repeats && ok; ++r) warm.push_back(OpenMs(f, &ok));
    if (!ok) return 1;
    const double mb = double(st.st_size) / 1e6;
    std::printf("%-48s %10.2f %12.2f %12.2f %10.1f %12.0f %12ld\n", f, mb, Median(cold),
                Median(warm), mb / 1e3 / (Median(warm) / 1e3), Median(faults), rss_kb);
  }
  std::printf("(medians of %d opens; an open checks identifier, version, verifier, the tables and "
              "the small sections, and from schema 5 leaves the large ones to their first use)\n",
              repeats);
  return 0;
}
