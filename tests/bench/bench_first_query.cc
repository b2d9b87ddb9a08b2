// bench_first_query: what the first vloc_localize of a process costs against
// the median one, and what vloc_localizer_create costs.
//
//   bench_first_query --map FILE --kapture QUERY_DIR [--queries 20] [--processes 5]
//                     [--threads 1] [--size 640] [--evict-map]
//
// Each of --processes runs is a fresh process (this program executed again),
// so every run starts cold in the process: nothing of OpenCV or libvloc is
// initialised, no heap is grown, the map is mapped anew. The page cache is NOT
// cold: the libraries and the dataset stay cached between runs, and the map
// file too unless --evict-map drops its pages (posix_fadvise DONTNEED) before
// each run. A run decodes its query images first (OpenCV imgcodecs, as an app
// gets frames from its camera), then times vloc_map_open,
// vloc_localizer_create and --queries calls of vloc_localize (the queries in
// turn), wall clock around each call. Prints one row per run and the medians
// over runs: first query, median query (of the others), their ratio, the page
// faults of creation, of the first and of the median query (getrusage, minor
// and major), and the per-stage times of the first query next to the median's.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <sys/resource.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "mapping/api_glue.h"
#include "mapping/photo.h"
#include "mapping/kapture.h"
#include "tool_main.h"
#include "vloc/vloc.h"

extern char** environ;

namespace vloc {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

long PageFaults() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt + u.ru_majflt;
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct Args {
  std::string map, kapture;
  unsigned queries = 20, processes = 5, size = 0;
  int threads = 1;
  bool evict_map = false, child = false;
};

// What one run measured; the child prints it as one line of numbers.
struct RunResult {
  double open_ms = 0, create_ms = 0, first_ms = 0, median_ms = 0;
  double create_faults = 0, first_faults = 0, median_faults = 0;  // page faults (getrusage)
  double first_stage[6] = {}, median_stage[6] = {};  // extract search vote verify pose other
  int localised = 0, queries = 0;
};

constexpr const char* kStageNames[6] = {"extract", "search", "vote", "verify", "pose", "other"};

void StagesOf(const vloc_stage_times& t, double out[6]) {
  out[0] = t.extract_ms;
  out[1] = t.search_ms;
  out[2] = t.vote_ms;
  out[3] = t.verify_ms;
  out[4] = t.pose_ms;
  out[5] = t.total_ms - t.extract_ms - t.search_ms - t.vote_ms - t.verify_ms - t.pose_ms;
}

int RunChild(const Args& args) {
  if (args.threads > 0) cv::setNumThreads(args.threads);
  const std::string qdir = ResolveKaptureSplit(args.kapture, "query");
  ImageDataset ds;
  const Status st = ReadKapture(qdir, false, &ds);
  if (!st.ok()) return tools::Fail(st.message);
  std::vector<cv::Mat> images;
  std::vector<vloc_camera> cameras;
  std::vector<vloc_gravity> gravity;
  std::vector<bool> has_gravity;
  for (const PosedImage& im : ds.images) {
    images.push_back(vloc::ReadImagePixels(im.path));
    if (images.back().empty()) return tools::Fail("cannot read " + im.path);
    cameras.push_back(ToVlocCamera(im.camera));
    const auto g = ds.accelerometer.find(im.timestamp);
    has_gravity.push_back(g != ds.accelerometer.end());
    gravity.push_back(has_gravity.back() ? ToVlocGravity(g->second) : vloc_gravity{});
  }
  if (images.empty()) return tools::Fail("no query images in " + qdir);

  RunResult r;
  char msg[512];
  auto t0 = std::chrono::steady_clock::now();
  vloc_map* map = nullptr;
  if (vloc_map_open(args.map.c_str(), &map, msg, sizeof(msg)) != VLOC_OK) return tools::Fail(msg);
  r.open_ms = MsSince(t0);
  vloc_localizer_options o{};
  vloc_localizer_options_default(&o);
  if (args.size) o.max_image_size = args.size;
  vloc_localizer* loc = nullptr;
  long faults0 = PageFaults();
  t0 = std::chrono::steady_clock::now();
  if (vloc_localizer_create(map, &o, &loc, msg, sizeof(msg)) != VLOC_OK) return tools::Fail(msg);
  r.create_ms = MsSince(t0);
  r.create_faults = double(PageFaults() - faults0);

  std::vector<double> rest, rest_faults;
  std::vector<std::vector<double>> rest_stage(6);
  for (unsigned q = 0; q < args.queries; ++q) {
    const size_t i = q % images.size();
    const vloc_image vi = ToVlocImage(images[i]);
    vloc_result res{};
    res.struct_size = sizeof(res);
    faults0 = PageFaults();
    t0 = std::chrono::steady_clock::now();
    const vloc_status s =
        vloc_localize(loc, &vi, &cameras[i], has_gravity[i] ? &gravity[i] : nullptr, &res);
    const double ms = MsSince(t0);
    const double faults = double(PageFaults() - faults0);
    r.localised += s == VLOC_OK;
    ++r.queries;
    double stages[6];
    StagesOf(res.times, stages);
    if (q == 0) {
      r.first_ms = ms;
      r.first_faults = faults;
      std::copy(stages, stages + 6, r.first_stage);
    } else {
      rest.push_back(ms);
      rest_faults.push_back(faults);
      for (int k = 0; k < 6; ++k) rest_stage[k].push_back(stages[k]);
    }
  }
  r.median_ms = Median(rest);
  r.median_faults = Median(rest_faults);
  for (int k = 0; k < 6; ++k) r.median_stage[k] = Median(rest_stage[k]);
  vloc_localizer_destroy(loc);
  vloc_map_close(map);
  std::printf("%.4f %.4f %.4f %.4f %d %d %.0f %.0f %.0f", r.open_ms, r.create_ms, r.first_ms,
              r.median_ms, r.localised, r.queries, r.create_faults, r.first_faults, r.median_faults);
  for (int k = 0; k < 6; ++k) std::printf(" %.4f %.4f", r.first_stage[k], r.median_stage[k]);
  std::printf("\n");
  return 0;
}

bool EvictFile(const std::string& path) {
  const int fd = open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool ok = posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED) == 0;
  close(fd);
  return ok;
}

// Runs this program again with --child and the same options; parses its line.
bool SpawnChild(const Args& args, RunResult* r) {
  std::vector<std::string> argv_s = {"/proc/self/exe", "--child", "--map", args.map, "--kapture",
                                     args.kapture, "--queries", std::to_string(args.queries),
                                     "--threads", std::to_string(args.threads)};
  if (args.size) {
    argv_s.push_back("--size");
    argv_s.push_back(std::to_string(args.size));
  }
  std::vector<char*> argv;
  for (std::string& s : argv_s) argv.push_back(&s[0]);
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0) return false;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return false;
  }
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof(buf))) > 0) out.append(buf, size_t(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return false;
  const char* p = out.c_str();
  int used = 0;
  if (std::sscanf(p, "%lf %lf %lf %lf %d %d %lf %lf %lf%n", &r->open_ms, &r->create_ms,
                  &r->first_ms, &r->median_ms, &r->localised, &r->queries, &r->create_faults,
                  &r->first_faults, &r->median_faults, &used) != 9) {
    return false;
  }
  p += used;
  for (int k = 0; k < 6; ++k) {
    if (std::sscanf(p, "%lf %lf%n", &r->first_stage[k], &r->median_stage[k], &used) != 2) return false;
    p += used;
  }
  return true;
}

int Run(const Args& args) {
  if (args.child) return RunChild(args);
  if (args.queries < 2) return tools::Fail("--queries must be at least 2");
  std::printf("bench_first_query: %s, %u queries per process, %u fresh processes, OpenCV threads "
              "%s, map pages %s\n",
              args.map.c_str(), args.queries, args.processes,
              args.threads > 0 ? std::to_string(args.threads).c_str() : "OpenCV's default",
              args.evict_map ? "evicted from the page cache before each process"
                             : "in the page cache (libraries and images always are)");
  std::printf("%4s %9s %10s %10s %10s %7s %10s | %13s %12s %13s\n", "run", "open ms",
              "create ms", "first ms", "median ms", "ratio", "localised", "create faults",
              "first faults", "median faults");
  std::vector<RunResult> runs;
  for (unsigned p = 0; p < args.processes; ++p) {
    if (args.evict_map && !EvictFile(args.map)) return tools::Fail("cannot evict " + args.map);
    RunResult r;
    if (!SpawnChild(args, &r)) return tools::Fail("run " + std::to_string(p) + " failed");
    std::printf("%4u %9.2f %10.2f %10.1f %10.1f %7.2f %7d/%-2d | %13.0f %12.0f %13.0f\n", p,
                r.open_ms, r.create_ms, r.first_ms, r.median_ms, r.first_ms / r.median_ms,
                r.localised, r.queries, r.create_faults, r.first_faults, r.median_faults);
    std::fflush(stdout);
    runs.push_back(r);
  }
  auto med = [&](auto get) {
    std::vector<double> v;
    for (const RunResult& r : runs) v.push_back(get(r));
    return Median(v);
  };
  std::vector<double> ratios;
  for (const RunResult& r : runs) ratios.push_back(r.first_ms / r.median_ms);
  std::printf("%4s %9.2f %10.2f %10.1f %10.1f %7.2f %10s | %13.0f %12.0f %13.0f   (medians over "
              "runs)\n",
              "all", med([](const RunResult& r) { return r.open_ms; }),
              med([](const RunResult& r) { return r.create_ms; }),
              med([](const RunResult& r) { return r.first_ms; }),
              med([](const RunResult& r) { return r.median_ms; }), Median(ratios), "",
              med([](const RunResult& r) { return r.create_faults; }),
              med([](const RunResult& r) { return r.first_faults; }),
              med([](const RunResult& r) { return r.median_faults; }));
  std::printf("\n%-10s %10s %10s   (per stage, vloc_result.times; medians over runs)\n", "stage",
              "first ms", "median ms");
  for (int k = 0; k < 6; ++k) {
    std::printf("%-10s %10.2f %10.2f\n", kStageNames[k],
                med([k](const RunResult& r) { return r.first_stage[k]; }),
                med([k](const RunResult& r) { return r.median_stage[k]; }));
  }
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("First vloc_localize of a process against the median one, over fresh processes.",
               "bench_first_query");
  vloc::tools::ConfigureApp(&app);
  vloc::Args a;
  app.add_option("--map", a.map, "The .vloc map")->required();
  app.add_option("--kapture", a.kapture, "kapture query folder")->required();
  app.add_option("--queries", a.queries, "vloc_localize calls per process (the queries in turn)")
      ->check(CLI::Range(2u, 100000u));
  app.add_option("--processes", a.processes, "Fresh processes")->check(CLI::Range(1u, 1000u));
  app.add_option("--threads", a.threads, "OpenCV threads; 0: OpenCV's default")
      ->check(CLI::Range(0, 256));
  app.add_option("--size", a.size, "Working size (default: the library's)");
  app.add_flag("--evict-map", a.evict_map, "Drop the map file's pages before each process");
  app.add_flag("--child", a.child, "(internal) one run, printed as one line")->group("");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
